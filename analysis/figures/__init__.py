"""Pages and figures of the PDF comparison report (:mod:`analysis.report`).

:mod:`analysis.figures.layout` owns the page mechanics (A4 landscape pages with a
title, a caption that says what to look at, a footer; tables that paginate; the
page that names a missing campaign).  :mod:`analysis.figures.pages` draws each
page from the context the report hands it (:class:`analysis.derived.Context`: the
tables :mod:`analysis.results` loaded and the values :mod:`analysis.derived`
derived from them).  Nothing here imports the report's modules, reads a file or a
results directory, or simulates; the only file written is the PDF itself.
"""
