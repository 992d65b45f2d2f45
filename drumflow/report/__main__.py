"""``python -m drumflow.report check REPORT.html --case CASE``."""

from drumflow.report.browser_check import main

raise SystemExit(main())
