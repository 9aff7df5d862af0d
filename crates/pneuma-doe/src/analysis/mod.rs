//! Statistics on responses.
