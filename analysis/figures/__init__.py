"""Pages and figures of the PDF comparison report (:mod:`analysis.report`).

:mod:`analysis.figures.layout` owns the page mechanics (A4 landscape pages with a
title, a caption that says what to look at, a footer; tables that paginate; the
page that names a missing campaign).  :mod:`analysis.figures.pages` draws each
page from numbers :mod:`analysis.report` has already derived from stored
results; nothing here reads a results directory or simulates.
"""
