import wmrfil


def test_package_imports() -> None:
    assert wmrfil.__version__
