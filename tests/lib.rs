//! (intentionally empty: the tests live in tests/tests/)
