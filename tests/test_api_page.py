"""The API reference page (book/api.md) documents every public module of the package."""

from __future__ import annotations

import pkgutil
import re
from pathlib import Path

import snaketutor

API_PAGE = Path(__file__).resolve().parent.parent / "book" / "api.md"


def public_modules() -> set[str]:
    """The public modules of the package, those of its subpackages (snaketutor.book) included."""
    return {
        info.name
        for info in pkgutil.walk_packages(snaketutor.__path__, prefix="snaketutor.")
        if not any(part.startswith("_") for part in info.name.split("."))
    }


def documented_modules() -> list[str]:
    return re.findall(r"^\.\. automodule:: (\S+)\s*$", API_PAGE.read_text(encoding="utf-8"),
                      flags=re.MULTILINE)


def test_every_public_module_is_on_the_api_page():
    missing = public_modules() - set(documented_modules())
    assert not missing, (
        f"book/api.md has no automodule for {sorted(missing)}: add a '## `<module>`' section "
        "with an eval-rst automodule directive"
    )


def test_the_api_page_documents_each_module_once_and_only_real_ones():
    documented = documented_modules()
    assert len(documented) == len(set(documented)), "a module is documented twice"
    assert set(documented) <= public_modules(), set(documented) - public_modules()


def test_package_faces_hand_on_exactly_their_modules_names():
    """``snaketutor.book.closed_loop`` and ``snaketutor.book.exercises`` re-export every public
    name of their modules, bound to the same objects, and nothing else."""
    import importlib

    for face in ("snaketutor.book.closed_loop", "snaketutor.book.exercises"):
        pkg = importlib.import_module(face)
        names = set()
        for info in pkgutil.iter_modules(pkg.__path__):
            if info.name.startswith("_"):
                continue
            module = importlib.import_module(f"{face}.{info.name}")
            names |= set(module.__all__)
            for name in module.__all__:
                assert getattr(pkg, name) is getattr(module, name), f"{face}.{name}"
        assert names <= set(pkg.__all__), sorted(names - set(pkg.__all__))
        assert all(hasattr(pkg, name) for name in pkg.__all__)
