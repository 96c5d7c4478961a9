"""Realisation: one module per corpus turns a planned sentence into words.

``concrete``, ``landmark`` and ``egocentric`` each define a ``Vocabulary`` (see
``navexplain.explanation.corpus``) as ``VOCABULARY``; ``find_corpus`` picks one.
"""
