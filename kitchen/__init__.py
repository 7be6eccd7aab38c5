"""Sophie's Kitchen, the second world of the seeds: a robot taught to bake a cake with SPARC or with
Interactive RL, by a person in the browser or by simulated teachers (``docs/kitchen.md``)."""
