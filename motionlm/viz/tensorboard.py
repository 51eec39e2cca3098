"""Figures into TensorBoard: a saved PNG logged as an image, so `tensorboard --logdir outputs/` shows plans.

:class:`EventWriter` writes TensorBoard event files with the ``tensorboard`` package's protocol
buffers only (no torch: importing torch for one figure cost the plan app a second): PNG images,
scalars and an HParams session, the records ``torch.utils.tensorboard.SummaryWriter`` writes for
``add_image``, ``add_scalar`` and ``add_hparams``. :func:`log_png` logs a PNG file with it or with
a torch SummaryWriter.
"""

from __future__ import annotations

import os
import socket
import struct
import time
from pathlib import Path
from typing import Mapping

import numpy as np


def _crc32c_table() -> tuple[int, ...]:
    out = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1  # Castagnoli, reflected
        out.append(c)
    return tuple(out)


_CRC32C = _crc32c_table()


def crc32c(data: bytes) -> int:
    """CRC-32C (Castagnoli) of ``data``, the checksum of TFRecord framing; crc32c(b"123456789") == 0xE3069283."""
    t = _CRC32C
    crc = 0xFFFFFFFF
    for b in data:
        crc = t[(crc ^ b) & 0xFF] ^ (crc >> 8)
    return crc ^ 0xFFFFFFFF


def _masked_crc(data: bytes) -> int:
    crc = crc32c(data)
    return (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF


def png_size(png: bytes) -> tuple[int, int, int]:
    """(height, width, channels) from a PNG's IHDR chunk; raises ValueError for other bytes."""
    if png[:8] != b"\x89PNG\r\n\x1a\n" or png[12:16] != b"IHDR":
        raise ValueError("not a PNG file (no PNG signature and IHDR chunk)")
    width, height = struct.unpack(">II", png[16:24])
    channels = {0: 1, 2: 3, 3: 3, 4: 2, 6: 4}.get(png[25], 3)  # colour type -> TensorBoard's colorspace
    return height, width, channels


class EventWriter:
    """An ``events.out.tfevents.*`` file in ``log_dir`` (created), written as TensorBoard reads it
    (TFRecord framing with masked CRC-32C, a ``brain.Event:2`` header). A context manager;
    records go to disk on :meth:`flush` / :meth:`close`."""

    def __init__(self, log_dir: str | os.PathLike) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        name = f"events.out.tfevents.{int(time.time())}.{socket.gethostname()}.{os.getpid()}.0"
        self.path = self.log_dir / name
        self._records: list[bytes] = []
        from tensorboard.compat.proto.event_pb2 import Event

        self._event = Event
        self._write(Event(wall_time=time.time(), file_version="brain.Event:2"))

    def _write(self, event) -> None:
        data = event.SerializeToString()
        head = struct.pack("<Q", len(data))
        self._records.append(head + struct.pack("<I", _masked_crc(head)) + data + struct.pack("<I", _masked_crc(data)))

    def _summary(self, values: list, step: int | None) -> None:
        from tensorboard.compat.proto.summary_pb2 import Summary

        self._write(self._event(wall_time=time.time(), step=int(step or 0), summary=Summary(value=values)))

    def add_png(self, tag: str, png: bytes, global_step: int | None = None) -> None:
        """Log the PNG bytes ``png`` as the image ``tag`` (what SummaryWriter.add_image shows)."""
        from tensorboard.compat.proto.summary_pb2 import Summary

        h, w, c = png_size(png)
        self._summary([Summary.Value(tag=tag, image=Summary.Image(height=h, width=w, colorspace=c,
                                                                  encoded_image_string=png))], global_step)

    def add_scalar(self, tag: str, value: float, global_step: int | None = None) -> None:
        from tensorboard.compat.proto.summary_pb2 import Summary

        self._summary([Summary.Value(tag=tag, simple_value=float(value))], global_step)

    def add_hparams(self, hparams: Mapping[str, float | str | bool], metrics: Mapping[str, float]) -> None:
        """One HParams session in this run (``SummaryWriter.add_hparams(..., run_name=".")``): the
        experiment summary, the session's hyperparameter values, its end, and the metrics as scalars."""
        from tensorboard.compat.proto.summary_pb2 import Summary, SummaryMetadata
        from tensorboard.plugins.hparams.api_pb2 import DataType, Experiment, HParamInfo, MetricInfo, MetricName, Status
        from tensorboard.plugins.hparams.plugin_data_pb2 import HParamsPluginData, SessionEndInfo, SessionStartInfo

        ssi = SessionStartInfo()
        infos = []
        for k, v in hparams.items():
            if isinstance(v, bool):
                ssi.hparams[k].bool_value, kind = v, "DATA_TYPE_BOOL"
            elif isinstance(v, (int, float)):
                ssi.hparams[k].number_value, kind = float(v), "DATA_TYPE_FLOAT64"
            else:
                ssi.hparams[k].string_value, kind = str(v), "DATA_TYPE_STRING"
            infos.append(HParamInfo(name=k, type=DataType.Value(kind)))
        exp = Experiment(hparam_infos=infos, metric_infos=[MetricInfo(name=MetricName(tag=k)) for k in metrics])
        for tag, data in (("_hparams_/experiment", HParamsPluginData(experiment=exp, version=0)),
                          ("_hparams_/session_start_info", HParamsPluginData(session_start_info=ssi, version=0)),
                          ("_hparams_/session_end_info", HParamsPluginData(
                              session_end_info=SessionEndInfo(status=Status.Value("STATUS_SUCCESS")), version=0))):
            meta = SummaryMetadata(plugin_data=SummaryMetadata.PluginData(plugin_name="hparams",
                                                                           content=data.SerializeToString()))
            self._summary([Summary.Value(tag=tag, metadata=meta)], None)
        for k, v in metrics.items():
            self.add_scalar(k, v)

    def flush(self) -> None:
        with open(self.path, "ab") as f:
            f.write(b"".join(self._records))
        self._records.clear()

    def close(self) -> None:
        self.flush()

    def __enter__(self) -> "EventWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def log_png(writer, tag: str, path: str | Path, global_step: int | None = None) -> None:
    """Log the PNG at ``path`` under ``tag``: its bytes as they are with an :class:`EventWriter`;
    with a torch SummaryWriter decoded (RGB, alpha dropped)."""
    if isinstance(writer, EventWriter):
        writer.add_png(tag, Path(path).read_bytes(), global_step)
        return
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))
    if img.dtype != np.uint8:
        img = (np.clip(img, 0, 1) * 255).astype(np.uint8)
    writer.add_image(tag, img[..., :3], global_step=global_step, dataformats="HWC")
