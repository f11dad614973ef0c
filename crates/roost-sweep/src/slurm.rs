//! Slurm (stub).
