from dem_cases.cli import entry

entry()
