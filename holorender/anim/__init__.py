"""Animations: turntable orbits (:mod:`.orbit`), their frames on disk (:mod:`.frames`) and
videos of them (:mod:`.video`)."""
