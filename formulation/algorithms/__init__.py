"""The algorithms that are not physics, written once and called by both back ends.

newton.py             the Newton stop test: energy norm |du.R| against the step's first one, or the
                      residual at its round-off floor (statics and dynamics alike)
stepping.py           static load stepping: secant predictor, cut-back (halve) and regrowth (double)
eigen.py              modal and buckling result entries from eigenvalues, the tangent's difference step
generalized_alpha.py  Chung-Hulbert parameters, Newmark relations, modified Newton with a kept
                      factorization, step control (fixed with cut-back, or adaptive), the time loop

The algorithms work on this rank's part of the unknown vectors as NumPy arrays (the direct back
end: the whole vector) and ask the back end, through a small adapter, for all that needs assembly,
a linear solve or a reduction over the ranks.  Each back end keeps its own assembly and linear
algebra, so the cross-check between them stays independent in everything but these definitions.
"""
