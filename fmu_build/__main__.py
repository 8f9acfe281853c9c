"""``python -m fmu_build --out DIR``: build and validate DIR/SBGMesh.fmu."""
import sys

from .cli import main

sys.exit(main())
