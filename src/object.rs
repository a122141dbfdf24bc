//! The tracked object: a closed, outward triangle mesh and the facts derived from it.
