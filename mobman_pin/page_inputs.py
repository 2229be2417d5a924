"""What may go into a page that people share: the robot's own meshes and texture images, nothing else.

A COLLADA (``.dae``) mesh names its textures in ``<library_images>`` ``<init_from>``
entries, and the meshcat visualizer reads each one and embeds it base64 in the
page. A mesh from elsewhere could name any readable file (``/home/me/.ssh/id_rsa``,
``../../../etc/passwd``). :func:`check_textures` allows a texture only inside
the mesh's package (:func:`mobman_pin.dynamics.urdf.package_root`: the nearest
folder holding a ``package.xml``, else the folder above the mesh's), and only an
image (by its first bytes). The meshes themselves are confined the same way when
the URDF is read (:func:`mobman_pin.dynamics.urdf.resolve_mesh`).
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree

from .dynamics.urdf import package_root
from .exceptions import DescriptionError

COLLADA = "{http://www.collada.org/2005/11/COLLADASchema}"

#: the first bytes of the image formats a browser (three.js's loaders) draws as textures
IMAGE_MAGIC = (b"\x89PNG\r\n\x1a\n", b"\xff\xd8\xff", b"GIF87a", b"GIF89a", b"BM", b"RIFF", b"II*\x00", b"MM\x00*")
#: formats without a signature, allowed by name
IMAGE_SUFFIXES = (".tga",)


def textures(dae: Path) -> list[str]:
    """The texture file names a COLLADA file's ``<library_images>`` gives, as written (as the meshcat visualizer reads them)."""
    try:
        images = ElementTree.parse(dae).find(f"{COLLADA}library_images")
    except (ElementTree.ParseError, OSError):
        return []  # not a COLLADA file the visualizer could read either: nothing of it goes into the page
    if images is None:
        return []
    return [e.text.strip() for e in images.iter() if "init_from" in e.tag and e.text and e.text.strip()]


def _is_image(path: Path) -> bool:
    if path.suffix.lower() in IMAGE_SUFFIXES:
        return True
    with path.open("rb") as f:
        head = f.read(16)
    return head.startswith(IMAGE_MAGIC) and (not head.startswith(b"RIFF") or head[8:12] == b"WEBP")


def check_textures(meshes: list[Path]) -> None:
    """Refuse a texture of a mesh in ``meshes`` that lies outside the mesh's package, is missing, or is not an image.

    Raises:
        DescriptionError: naming the mesh, the texture as written, where it resolves to, and why.
    """
    for dae in meshes:
        if dae.suffix.lower() != ".dae":
            continue
        root = package_root(dae.parent, up=1)
        for name in textures(dae):
            path = Path(name)
            resolved = (path if path.is_absolute() else dae.parent / path).resolve()
            why = None
            if not resolved.is_relative_to(root):
                why = f"outside the mesh's package {root}: a texture is read only from inside it"
            elif not resolved.is_file():
                why = "missing"
            elif not _is_image(resolved):
                why = "not an image (PNG, JPEG, GIF, BMP, WebP, TIFF or TGA)"
            if why is not None:
                raise DescriptionError(f"mesh {dae}: texture {name!r} (at {resolved}) is {why}; it would be embedded "
                                       "in the page: fix or remove the mesh's <init_from>")  # fmt: skip


__all__ = ["IMAGE_MAGIC", "check_textures", "textures"]
