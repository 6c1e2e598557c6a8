"""The package imports and exposes its error hierarchy."""

import wheelflat_rs as wf


def test_version_and_errors():
    assert isinstance(wf.__version__, str) and wf.__version__.count(".") == 2
    assert issubclass(wf.ConvergenceError, wf.WheelflatError)
    assert issubclass(wf.PcaTooSmallError, wf.WheelflatError)
    assert issubclass(wf.IntegrationError, wf.WheelflatError)
    assert issubclass(wf.WheelflatError, Exception)
