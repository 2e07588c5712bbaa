"""Batched tensor helpers in torch: rotations (quaternions are (w, x, y, z), MuJoCo's order) and masked writes."""

from __future__ import annotations

import torch


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    w, xyz = q[..., :1], q[..., 1:]
    t = 2.0 * torch.cross(xyz, v, dim=-1)
    return v + w * t + torch.cross(xyz, t, dim=-1)


def quat_rotate_inverse(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate world-frame vectors v into the frame of q (apply the conjugate rotation)."""
    w, xyz = q[..., :1], q[..., 1:]
    t = 2.0 * torch.cross(xyz, v, dim=-1)
    return v - w * t + torch.cross(xyz, t, dim=-1)


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product a * b."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        dim=-1,
    )


def quat_mul_matrix(b: torch.Tensor) -> torch.Tensor:
    """The 4x4 matrix M with quat_mul(a, b) == a @ M for quaternion rows a: multiplying many quaternions
    by one fixed b in a single matmul instead of ~30 elementwise kernels."""
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack((torch.stack((bw, bx, by, bz)), torch.stack((-bx, bw, -bz, by)),
                        torch.stack((-by, bz, bw, -bx)), torch.stack((-bz, -by, bx, bw))))


def yaw_from_quat(q: torch.Tensor) -> torch.Tensor:
    """Heading angle of the body x axis projected on the ground plane."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def random_quat(n: int, device, generator: torch.Generator | None = None) -> torch.Tensor:
    """Uniformly distributed unit quaternions (Shoemake's method)."""
    u = torch.rand(n, 3, device=device, generator=generator)
    r1, r2 = torch.sqrt(1.0 - u[:, 0]), torch.sqrt(u[:, 0])
    t1, t2 = 2.0 * torch.pi * u[:, 1], 2.0 * torch.pi * u[:, 2]
    return torch.stack((r2 * torch.cos(t2), r1 * torch.sin(t1), r1 * torch.cos(t1), r2 * torch.sin(t2)), dim=-1)


def wrap_to_pi(angles: torch.Tensor) -> torch.Tensor:
    return torch.remainder(angles + torch.pi, 2.0 * torch.pi) - torch.pi


def where_into(mask: torch.Tensor, value: torch.Tensor, dst: torch.Tensor) -> None:
    """``dst[:] = torch.where(mask, value, dst)`` in one kernel instead of two (a where, then a copy): the masked
    resets run every step of a captured env step, where each small kernel costs a few microseconds."""
    torch.where(mask, value, dst, out=dst)
