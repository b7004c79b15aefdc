"""A drawn report figure finished one way everywhere: titled, laid out, saved whole, closed."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..core.files import save_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def finish_figure(figure: Figure, path: Path, dpi: int, title: str = "") -> None:
    """Give ``figure`` its title (if any), lay it out, save it to ``path`` and free it."""
    import matplotlib.pyplot as plt  # the caller drew with pyplot: this import is free

    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    save_figure(figure, path, dpi=dpi)
    plt.close(figure)
