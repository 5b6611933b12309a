"""The project's YAML reader: PyYAML's safe loader, read as YAML 1.2 reads two things that 1.1 does not.

Used for every file a user writes (hyperparameter files, run configurations, suite files)."""

from __future__ import annotations

import re
from typing import Any

_FLOAT_EXPONENT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


def yaml_loader() -> Any:
    """PyYAML's safe loader that also reads ``3e-4`` as a number (YAML 1.2; 1.1 needs ``3.0e-4``) and refuses
    a key given twice in one mapping (PyYAML keeps the last silently; YAML 1.2 says keys are unique); keys
    that a merge (``<<``) brings in may still be overridden."""
    import yaml

    class Loader(yaml.SafeLoader):
        def construct_mapping(self, node: Any, deep: bool = False) -> Any:
            if isinstance(node, yaml.MappingNode):
                first: dict[Any, int] = {}
                for key_node, _ in node.value:
                    if key_node.tag == "tag:yaml.org,2002:merge":
                        continue
                    key = self.construct_object(key_node, deep=True)
                    try:
                        seen = key in first
                    except TypeError:  # an unhashable key: the base class says so
                        continue
                    if seen:
                        why = f"the key {key!r} is given twice (first on line {first[key] + 1})"
                        raise yaml.constructor.ConstructorError(None, None, why, key_node.start_mark)
                    first[key] = key_node.start_mark.line
            return super().construct_mapping(node, deep=deep)

    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_EXPONENT, list("-+0123456789."))
    return Loader
