"""Report layer (the only home of matplotlib): figures, report.html, report.pdf and the pilot briefing.

It reads result objects (``toolkit.report.content.StudyReport``, ``toolkit.study.scoring``) and never simulates or
estimates.
"""
