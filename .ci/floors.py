"""Print the floor pins of pyproject.toml: every ``name>=X`` as ``name==X``.

``python3 .ci/floors.py [extra ...]`` prints the runtime dependencies' floors and those
of the named optional-dependency groups, one requirement a line, for
``pip install -r``. A dependency without a ``>=`` floor is printed as it stands.
"""

import re
import sys
import tomllib
from pathlib import Path

project = tomllib.loads((Path(__file__).parent.parent / "pyproject.toml").read_text())["project"]
requirements = list(project["dependencies"])
for extra in sys.argv[1:]:
    requirements += project["optional-dependencies"][extra]
for requirement in requirements:
    print(re.sub(r">=\s*([^,;\s]+)", r"==\1", requirement))
