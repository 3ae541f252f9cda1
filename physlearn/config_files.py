"""The YAML configs shipped with the package, and how ``--config`` finds one by name or by path.

The configs live in the repository's top-level ``configs/`` and reach the package as ``physlearn/configs`` (a
symlink to it in the checkout; real files in a wheel), so ``--config catch`` or ``--config configs/catch.yaml``
works from any directory, in a checkout, an editable install or an installed wheel alike.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath

#: The packaged configs (``physlearn/configs``, the checkout's ``configs/``).
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
CONFIG_SUFFIX = ".yaml"
#: A leading ``configs/``, as in the README's commands written for the repository root, is the packaged dir.
_CONFIGS_PREFIX = "configs"


def packaged_configs() -> list[str]:
    """Names of the packaged configs (``catch``, ``data/train``, ...), sorted."""
    return sorted(str(p.relative_to(CONFIG_DIR).with_suffix("")) for p in CONFIG_DIR.rglob(f"*{CONFIG_SUFFIX}"))


def resolve_config_path(name_or_path: str) -> str:
    """The file ``--config`` means: an existing file as given; otherwise the packaged config it names.

    ``catch``, ``catch.yaml``, ``configs/catch.yaml`` and ``data/train`` all name packaged configs. A directory of
    that name (``./data/test``, where the README's commands write the test set) is no config file, so it does not
    hide the packaged ``data/test``; a local file always wins over a packaged name. Anything else is returned
    unchanged, so the config loader reports the missing file by the name the user typed.
    """
    if Path(name_or_path).expanduser().is_file():
        return name_or_path
    parts = PurePosixPath(name_or_path.replace("\\", "/")).parts
    if parts and parts[0] == _CONFIGS_PREFIX:
        parts = parts[1:]
    if not parts or ".." in parts or PurePosixPath(name_or_path).is_absolute():
        return name_or_path
    candidate = CONFIG_DIR.joinpath(*parts)
    if candidate.suffix != CONFIG_SUFFIX:
        candidate = candidate.with_name(candidate.name + CONFIG_SUFFIX)
    return str(candidate) if candidate.is_file() else name_or_path
