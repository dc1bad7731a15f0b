"""Build glue for the one thing pyproject.toml cannot say: the optional C speed-up.

The decoder's hot loop has a C twin (creature_tui/protocol/_speedups.c). It is optional:
where no compiler is at hand the build goes on without it and the pure Python path gives
the same results, only slower (creature_tui.protocol.speedups.IMPLEMENTATION says which).
The themes directory ships inside the package as creature_tui/_themes.
"""

from setuptools import Extension, find_packages, setup

setup(
    ext_modules=[
        Extension(
            "creature_tui.protocol._speedups",
            sources=["creature_tui/protocol/_speedups.c"],
            optional=True,
            extra_compile_args=["-O2"],
        )
    ],
    packages=[*find_packages(include=["creature_tui", "creature_tui.*"]), "creature_tui._themes"],
    package_dir={"creature_tui._themes": "themes"},
    package_data={"creature_tui._themes": ["*.yaml"], "creature_tui.examples": ["*.yaml"]},
)
