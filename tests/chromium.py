"""Where the browser tests find Chromium, and how they start it headless (Playwright, never `playwright install`)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
"""Executables tried on PATH, in this order."""
FALLBACK = "/usr/bin/chromium"
"""Debian's package, where PATH does not reach it."""

# Headless WebGL through SwiftShader; Playwright supplies a fresh --user-data-dir itself.
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def find_chromium() -> str | None:
    """The first Chromium found on PATH, else Debian's path if it exists, else None."""
    for name in NAMES:
        found = shutil.which(name)
        if found:
            return found
    return FALLBACK if Path(FALLBACK).exists() else None


def launch(playwright):
    """A headless Chromium, or a skip that says why there is none."""
    path = find_chromium()
    if path is None:
        pytest.skip(f"no Chromium on PATH ({', '.join(NAMES)}) nor at {FALLBACK}: apt-get install chromium")
    return playwright.chromium.launch(executable_path=path, args=FLAGS)
