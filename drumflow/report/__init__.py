"""The report layer: how a campaign is shown to the physicist who judges the model.

- :mod:`drumflow.report.case_figures`: per case, the velocity profile, the
  volume fraction and temperature, the run's time series and diagnostics;
- :mod:`drumflow.report.campaign_figures`: Eq. 14, Eq. 17, the verdicts (and
  the front page's verdict table), the fitted parameters and the cost;
- :mod:`drumflow.report.rival_figures`: the model against its rivals, mu(I) and
  the end walls' share;
- :mod:`drumflow.report.html`: the small HTML pages the tables are written as;
- :mod:`drumflow.report.browser_check`: the report opened in headless
  Chromium, clicked through and screenshotted.

Importing this package imports no plotting library; the figure modules do.
"""
