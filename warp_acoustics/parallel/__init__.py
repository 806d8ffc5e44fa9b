"""The solver on several MPI ranks: the world and its collectives (distributed.py), each rank's
slab with its halo (ranks.py), and the one halo exchange (halo.py). Needs the ``[mpi]`` extra."""
