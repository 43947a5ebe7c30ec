//! Build backends: reference (thesis Alg. 2.1/2.2), cpu (fast, exact), gpu (issue 3).
