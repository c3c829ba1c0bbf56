"""`python -m grains FILE`: a one-line summary of a checkpoint, accumulator, fields.csv or dump."""

import sys

from grains.io import main

sys.exit(main(sys.argv))
