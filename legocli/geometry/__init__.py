"""Pure numpy geometry: angles, planar and spatial poses, circles and segments.

Quaternions are ``(x, y, z, w)`` everywhere in legocli (PyBullet's order); the Pinocchio boundary
converts once.
"""
