//! Exports for controllers and people: C header, NumPy, PNG, rectangle atlas. Issue 6.
