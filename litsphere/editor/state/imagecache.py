"""The project's source images, loaded once and kept while their file or swatch stays the same."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from litsphere.core.files.images import load_image
from litsphere.core.projectfile.swatches import make_swatch


class ImageCache:
    """Name -> SourceImage for a project; a new dict whenever the set of images changes.

    A new dict (not an updated one) lets the bakers see that the images changed. An image that
    fails to load is reported through ``on_error`` once and left out (its triangles are skipped
    by the bake with a warning), until the project's images change again.
    """

    def __init__(self):
        self.images: dict = {}
        self.key: str | None = None

    @staticmethod
    def _key(project) -> str:
        # cheap (called several times a frame): no filesystem access beyond the base folder
        return repr((str(project.base_dir), sorted(
            (k, str(v.path) if v.path is not None else None, repr(v.swatch))
            for k, v in project.images.items())))

    def get(self, project, on_error: Callable[[str], None]) -> dict:
        key = self._key(project)
        if key != self.key:
            self.images = self._load(project, on_error)
            self.key = key
        return self.images

    def put(self, project, name: str, image, on_error: Callable[[str], None]) -> None:
        """Add an image the caller has just loaded (so it is not read twice)."""
        images = dict(self.get(project, on_error))
        images[name] = image
        self.images, self.key = images, self._key(project)

    def _load(self, project, on_error: Callable[[str], None]) -> dict:
        new = {}
        for name, ref in project.images.items():
            have = self.images.get(name)
            try:
                if ref.swatch is not None:
                    same = have is not None and getattr(have, "_spec", None) == ref.swatch
                    new[name] = have if same else make_swatch(ref.swatch, name)
                    new[name]._spec = ref.swatch
                elif ref.path is not None:
                    p = project.resolve(ref.path).resolve()
                    same = have is not None and have.path is not None and Path(have.path).resolve() == p
                    new[name] = have if same else load_image(p, name)
            except Exception as exc:  # noqa: BLE001 - a bad image: report it, keep going
                on_error(f"image {name!r}: {exc}")
        return new
