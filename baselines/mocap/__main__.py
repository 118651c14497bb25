import sys

from baselines.mocap.cli import main

sys.exit(main())
