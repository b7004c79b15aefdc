"""A drawn report figure finished one way everywhere: titled, laid out, saved whole, closed."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..core.files import save_figure
from .lazy_pyplot import plt

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def finish_figure(figure: Figure, path: Path, dpi: int, title: str = "") -> None:
    """Give ``figure`` its title (if any), lay it out, save it to ``path`` and free it."""
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    save_figure(figure, path, dpi=dpi)
    plt.close(figure)
