"""Independent reference solvers used by the tests to check kcsusp.

Nothing in this package imports or copies code from ``kcsusp``; it depends only on
numpy, scipy and the standard library, so that agreement between the two is evidence
rather than tautology.
"""
