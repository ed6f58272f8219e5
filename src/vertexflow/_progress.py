"""Progress bars, shown only when a caller asks (the command line does; the library
never does by default)."""

from __future__ import annotations


def progress_bar(total: int, enabled: bool, **options):
    """A tqdm bar over ``total`` items if ``enabled``, else a bar that shows nothing."""
    from tqdm.auto import tqdm

    return tqdm(total=total, disable=not enabled, dynamic_ncols=True, mininterval=0.5, **options)
