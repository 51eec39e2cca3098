"""Language models over pose sentences: the Scorer protocol, n-gram and neural models."""
