"""How the training tools finish a matplotlib figure: an optional title, a tight layout, the PNG, the figure closed."""

from __future__ import annotations

from typing import Optional


def save_figure(fig, path, dpi: int, title: Optional[str] = None, fontsize: float = 9) -> None:
    import matplotlib.pyplot as plt

    if title is not None:
        fig.suptitle(title, fontsize=fontsize)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
