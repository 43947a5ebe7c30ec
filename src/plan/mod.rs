//! Path planning on C-space sections and the full grid (thesis ch. 3). Issue 4.
