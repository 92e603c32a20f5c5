import pytest

from viewplan.errors import ViewplanValueError
from viewplan.registry import Registry


def test_registered_classes_are_named_listed_and_found():
    registry = Registry("widget")

    @registry.register("zeta")
    class Zeta:
        pass

    @registry.register("alpha")
    class Alpha:
        pass

    assert registry.names() == ["alpha", "zeta"]
    assert registry.get("zeta") is Zeta and Zeta.name == "zeta"


def test_a_name_is_refused_twice_and_unknown_names_list_the_known_ones():
    registry = Registry("widget")
    registry.register("alpha")(type("Alpha", (), {}))
    with pytest.raises(ViewplanValueError, match="widget name 'alpha' is already registered"):
        registry.register("alpha")(type("Other", (), {}))
    with pytest.raises(ViewplanValueError, match="unknown widget 'beta'; known: alpha"):
        registry.get("beta")
