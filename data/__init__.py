"""The shipped lab, installed as the package data ``labkit.shipped``.

The files beside this one (step tests, closed-loop runs, the set-point profile,
``lab.toml`` and ``rig_params.toml``) are made by the project's virtual rig; see
README.md here. Installed, labkit finds them with :mod:`importlib.resources`, so the
defaults work from any folder, not only from a checkout.
"""
