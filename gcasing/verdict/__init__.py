"""The verdict: the legs' wrench systems (Sec. III.B), the inverse Jacobian (Eq. (28)), the
classes' conditions (Sec. IV), the closed-loop verdict, and one call from a pose to its
answer (``analysis``); the design card's ``gcasing.screws``, ``gcasing.wrenches`` and
``gcasing.classify`` are its core, at the package's root.

See docs/architecture.md.
"""
