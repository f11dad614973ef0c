//! Merge (stub).
