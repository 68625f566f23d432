"""What comes out of lmicons for other tools and for papers: a proof's matrices as NumPy,
MATLAB or CSV files (:mod:`~lmicons.reports.export`), LaTeX tables of a ``max-h`` result or
a study (:mod:`~lmicons.reports.latex`), and figures: the ladder of a ``max-h`` run
(:mod:`~lmicons.reports.ladderplot`), the certified rates against ``h``
(:mod:`~lmicons.reports.ratecurve`) and the level sets of a certificate in the 2-D
disagreement plane of three agents (:mod:`~lmicons.reports.levelset`). Figures are plain
:class:`matplotlib.figure.Figure` objects (no pyplot), as :mod:`lmicons.simulation.plot`
draws them; matplotlib is imported only when one is drawn.
"""
