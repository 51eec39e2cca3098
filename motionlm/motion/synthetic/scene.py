"""The scene of one trial: the floor, the beam, and the hand supports beside the walkway.

The walkway runs from x=0 to x=walk_m along y=0 in the world; a forward trial starts at x=0, a
reverse one at x=walk_m, so a support on the world's +y side is on the walker's left in one
direction and on the right in the other (the paper's left/right symmetry). The support's margins
are drawn from the walker's start and end, so a mirrored replay sees the same scene mirrored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionlm.motion.record import Surface, floor
from motionlm.motion.synthetic.config import SyntheticConfig, TaskSpec


def uniform(rng: np.random.Generator, r: tuple[float, float]) -> float:
    """One draw from the range ``r`` (its low end where it is a single value)."""
    return float(rng.uniform(r[0], r[1])) if r[1] > r[0] else float(r[0])


@dataclass(frozen=True, slots=True)
class HandSupport:
    """A support beside the walk, in the walker's path frame (u along the walk, v to the left).

    kind: "handrail" or "table"; u_start_m..u_end_m its span along the walk; v_m the lateral
    position of a holding hand's centre; z_m that centre's height (on the rail, on the table top).
    """

    kind: str
    u_start_m: float
    u_end_m: float
    v_m: float
    z_m: float


@dataclass(frozen=True, slots=True)
class Scene:
    surfaces: tuple[Surface, ...]
    ground_z_m: float  # the height the feet stand at (floor or beam top)
    supports: dict[int, tuple[str, float, float, float, float]]  # world side -> (kind, x0, x1, |y| of the hand, hand z)

    def hand_support(self, world_side: int, dirn: int, walk_m: float, walker_side: float) -> HandSupport | None:
        """The support on ``world_side`` as the walker (direction ``dirn``) sees it, or None."""
        if world_side not in self.supports:
            return None
        kind, x0, x1, lat_abs, zc = self.supports[world_side]
        start = 0.0 if dirn > 0 else walk_m
        ua, ub = sorted((dirn * (x0 - start), dirn * (x1 - start)))
        return HandSupport(kind=kind, u_start_m=ua, u_end_m=ub, v_m=walker_side * lat_abs, z_m=zc)


def handrail_surface(side: int, x0_m: float, x1_m: float, *, lateral_m: float, axis_z_m: float,
                     radius_m: float) -> Surface:
    """The handrail on world side ``side`` (+1: y > 0, named ``handrail_left``; -1: ``handrail_right``)
    from x0_m to x1_m along the walk: its axis at ``|y| = lateral_m``, height ``axis_z_m``."""
    return Surface(name=f"handrail_{'left' if side > 0 else 'right'}", kind="handrail", shape="segment",
                   p0_m=(x0_m, side * lateral_m, axis_z_m), p1_m=(x1_m, side * lateral_m, axis_z_m), radius_m=radius_m)


def table_surface(side: int, x0_m: float, x1_m: float, *, near_edge_m: float, depth_m: float, top_m: float) -> Surface:
    """The table top on world side ``side`` (``table_left`` / ``table_right``) from x0_m to x1_m along
    the walk: near edge at ``|y| = near_edge_m``, ``depth_m`` deep, top at ``top_m``."""
    return Surface(name=f"table_{'left' if side > 0 else 'right'}", kind="table", shape="box",
                   center_m=((x0_m + x1_m) / 2, side * (near_edge_m + depth_m / 2), top_m),
                   half_extent_m=((x1_m - x0_m) / 2, depth_m / 2))


def build_scene(cfg: SyntheticConfig, task: TaskSpec, rng: np.random.Generator, walk_m: float, dirn: int) -> Scene:
    """Surfaces in the world frame and the hand supports per world side (+1: y > 0, -1: y < 0)."""
    geo, hands = cfg.geometry, cfg.hands
    surfaces = [floor(0.0)]
    ground_z = 0.0
    if task.beam:
        ground_z = geo.beam_height_m
        length = walk_m + 1.0
        surfaces.append(Surface(name="beam", kind="beam", shape="box",
                                center_m=(walk_m / 2, 0.0, geo.beam_height_m),
                                half_extent_m=(length / 2, geo.beam_width_m / 2)))
    sides: dict[int, tuple] = {}
    # both supports of a two-support task stand along the same stretch of the walk (a corridor
    # with a rail on one side and a table on the other), each end shifted a little
    from_start0 = uniform(rng, geo.support_start_m)
    before_end0 = uniform(rng, geo.support_end_m)
    for side, kind in zip((1, -1), task.supports):
        shift = geo.support_stagger_m
        from_start = float(np.clip(from_start0 + rng.uniform(-shift, shift), *geo.support_start_m))
        before_end = float(np.clip(before_end0 + rng.uniform(-shift, shift), *geo.support_end_m))
        x0, x1 = (from_start, walk_m - before_end) if dirn > 0 else (before_end, walk_m - from_start)
        if kind == "handrail":
            top = uniform(rng, geo.handrail_height_m)
            lat = uniform(rng, geo.handrail_lateral_m)
            r = geo.handrail_radius_m
            zc = top - r
            surfaces.append(handrail_surface(side, x0, x1, lateral_m=lat, axis_z_m=zc, radius_m=r))
            sides[side] = ("handrail", x0, x1, lat, top + hands.contact_offset_m)
        else:
            top = uniform(rng, geo.table_height_m)
            edge = uniform(rng, geo.table_near_edge_m)
            depth = geo.table_depth_m
            surfaces.append(table_surface(side, x0, x1, near_edge_m=edge, depth_m=depth, top_m=top))
            sides[side] = ("table", x0, x1, edge + hands.table_inset_m, top + hands.contact_offset_m)
    return Scene(surfaces=tuple(surfaces), ground_z_m=ground_z, supports=sides)


__all__ = ["HandSupport", "Scene", "build_scene", "handrail_surface", "table_surface", "uniform"]
