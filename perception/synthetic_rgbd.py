"""Deprecated since 0.2: ``python -m perception.synthetic_rgbd OUT`` is now
``python -m kg.synthetic.rgbd OUT``.

The seeded generators moved to :mod:`kg.synthetic`, above perception and grounding, because
their ground truth is written in grounding terms. The README documented this command, so it
keeps working for one release (removed in 0.3) with a DeprecationWarning; it is the one
import from perception upwards, listed in the import contracts (``pyproject.toml``).
"""

import warnings

__all__: list[str] = []

warnings.warn(
    "`python -m perception.synthetic_rgbd` is deprecated and will be removed in 0.3: "
    "use `python -m kg.synthetic.rgbd`",
    DeprecationWarning,
    stacklevel=1,
)

if __name__ == "__main__":
    from kg.synthetic.rgbd import main

    raise SystemExit(main())
