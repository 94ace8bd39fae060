"""``python -m saliency_landing.cli``: the same as ``saliency-landing``."""

import sys

from . import main

sys.exit(main())
