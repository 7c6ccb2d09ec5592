//! railfdi on a fleet's archive.
