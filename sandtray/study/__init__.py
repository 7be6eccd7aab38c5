"""Simulated studies: the study file and its sessions (:mod:`.design`), running them locally or on
Ray (:mod:`.runner`, :mod:`.cluster`), the tidy table (:mod:`.table`), the figures (:mod:`.analysis`)
and the report (:mod:`.report`). See docs/studies.md."""
