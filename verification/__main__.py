import sys

from verification.report import main

sys.exit(main())
