"""Typical wrong answers to the exercises, one module per unit (``unitNN.py``).

Each module defines ``WRONG = {"unitNN.exercise": {"what is wrong": "source", ...}}``:
the source defines the exercise's function (the name in the exercise cell's metadata
``koopedu.function``) the way a learner typically gets it wrong. ``tests/test_exercises.py``
runs each one after the notebook's imports cell and requires the public check to fail. The
entry named ``"wrapper of the library's reference"`` only calls koopedu's own answer; the
check must refuse it (koopedu.course.guard).

A module may also define ``RIGHT`` in the same form: correct alternatives to the master
(``lstsq`` for the normal equations, a loop for vectorized code, another solver), each of
which must pass the public check and the hidden tests.
"""
