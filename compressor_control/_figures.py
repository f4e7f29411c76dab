"""The one helper every layer's ``.plot()`` shares: axes to draw on."""


def axes(ax=None, *, figsize=(8.0, 5.0)):
    """``ax``, or the axes of a new figure (matplotlib is imported only when drawing)."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax
