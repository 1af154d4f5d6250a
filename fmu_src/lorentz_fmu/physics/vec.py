"""Three-vector helpers on plain tuples (standard library only: ships inside the FMUs)."""

import math

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


def dot(a: Vec3, b: Vec3) -> float:
    """Scalar product, in the product of the operands' units."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec3, b: Vec3) -> Vec3:
    """Vector product a × b, in the product of the operands' units."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def norm(a: Vec3) -> float:
    """Euclidean length, in the operand's unit."""
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def matvec(m: Mat3, v: Vec3) -> Vec3:
    """m v."""
    return (dot(m[0], v), dot(m[1], v), dot(m[2], v))


def tmatvec(m: Mat3, v: Vec3) -> Vec3:
    """mᵀ v (for a rotation matrix, the inverse rotation)."""
    return (
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    )
