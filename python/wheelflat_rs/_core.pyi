# Type stubs of the compiled module wheelflat_rs._core.
# Sections are kept apart by topic; keep each in sync with crates/wheelflat-py/src/<topic>.rs.

__version__: str

class WheelflatError(Exception): ...
class ConvergenceError(WheelflatError): ...
class PcaTooSmallError(WheelflatError): ...
class IntegrationError(WheelflatError): ...

# --- contact (crates/wheelflat-py/src/contact.rs) ---

# --- geometry (crates/wheelflat-py/src/geometry.rs) ---

# --- dynamics (crates/wheelflat-py/src/dynamics.rs) ---
