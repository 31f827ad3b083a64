"""
Shared fixtures of the physics tests: random designs, rigid transformations, example configs.

The helpers here are written from first principles (cross products, energy), not with the
package's own assembly, so that the tests that use them check the package independently.
"""

from dataclasses import replace
from pathlib import Path
import time
from typing import Callable, Iterator

from domain_lock import release_all
from mount_analysis.model import Body, Mount, MountingSystem, rotation_matrix
from mount_analysis.params import Configuration, load_configuration
import numpy as np
import pytest

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'


def euler_angles_deg(theta: np.ndarray) -> np.ndarray:
    """
    Return the Eq. (4) angles (theta, phi, psi) in degrees of a rotation matrix Theta.

    Eq. (4) has Theta[2, 0] = sin(phi), Theta[2, 1] = -sin(theta) cos(phi),
    Theta[2, 2] = cos(theta) cos(phi), Theta[0, 0] = cos(phi) cos(psi) and
    Theta[1, 0] = -cos(phi) sin(psi); phi is taken in [-90, 90] deg.
    """
    phi = np.arcsin(np.clip(theta[2, 0], -1.0, 1.0))
    angle = np.arctan2(-theta[2, 1], theta[2, 2])
    psi = np.arctan2(-theta[1, 0], theta[0, 0])
    return np.degrees([angle, phi, psi])


def transform_axes(angles_deg: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """
    Return the Euler angles of a mount's axes after an orthogonal map (rotation or mirror).

    The axes become transform @ Theta; for a mirror (det -1) the p axis is flipped back, which
    leaves a tri-axial element unchanged (its rates act along lines, not directions).
    """
    axes = transform @ rotation_matrix(angles_deg)
    if np.linalg.det(axes) < 0.0:
        axes[:, 0] = -axes[:, 0]
    return euler_angles_deg(axes)


def transform_system(system: MountingSystem, transform: np.ndarray) -> MountingSystem:
    """
    Return the system moved by an orthogonal 3x3 map: body, mounts, dampers, torque axis.

    Positions and axes map as vectors, the inertia as a tensor (S J S^T) and the torque axis
    as a pseudo-vector (det(S) S t).
    """
    s = np.asarray(transform, dtype=float)
    mounts = []
    for mount in system.mounts:
        mounts.append(replace(
            mount,
            position=s @ mount.position,
            orientation_deg=transform_axes(mount.orientation_deg, s),
            damper_position=s @ mount.effective_damper_position,
            damper_orientation_deg=transform_axes(mount.effective_damper_orientation_deg, s)))
    body = Body(system.body.mass, s @ system.body.inertia @ s.T)
    return replace(system, body=body, mounts=tuple(mounts),
                   torque_axis=np.linalg.det(s) * (s @ system.torque_axis))


def mirror_mounts(system: MountingSystem, axis: int) -> MountingSystem:
    """
    Return the system with the mirror images of its mounts added.

    The mirror plane is normal to body axis ``axis``; the pattern is mirror-symmetric, and so
    is the system when its body is.
    """
    mirror = np.diag([-1.0 if i == axis else 1.0 for i in range(3)])
    images = transform_system(system, mirror).mounts
    names = 'xyz'[axis]
    images = tuple(replace(m, name=f'{m.name}_{names}') for m in images)
    return replace(system, mounts=system.mounts + images)


def scale_units(system: MountingSystem, length: float, mass: float) -> MountingSystem:
    """
    Return the system in other consistent units (the same second).

    Lengths are multiplied by ``length`` and masses by ``mass``; forces then scale by
    mass * length, so stiffness and damping rates scale by ``mass``.
    """
    mounts = tuple(replace(
        m, position=length * m.position, damper_position=length * m.effective_damper_position,
        stiffness=mass * m.stiffness, damping=mass * m.damping) for m in system.mounts)
    body = Body(mass * system.body.mass, mass * length ** 2 * system.body.inertia)
    return replace(system, body=body, mounts=mounts)


def generalised_transform(transform: np.ndarray) -> np.ndarray:
    """Return the 6x6 map of q for an orthogonal 3x3 map: blockdiag(S, det(S) S)."""
    s = np.asarray(transform, dtype=float)
    g = np.zeros((6, 6))
    g[:3, :3] = s
    g[3:, 3:] = np.linalg.det(s) * s
    return g


def reference_element_matrix(rates: np.ndarray, theta: np.ndarray,
                             position: np.ndarray) -> np.ndarray:
    """
    Return the 6x6 matrix of a tri-axial element from its strain energy.

    With local axes e_j (columns p, q, r of Theta) and rates (k_b, k_c, k_a) along them, the
    stretch along e_j is e_j . (x_t + theta x r) = [e_j; r x e_j] . q, so that
    K = sum_j k_j g_j g_j^T with g_j = [e_j; r x e_j].
    """
    k_a, k_b, k_c = rates
    matrix = np.zeros((6, 6))
    for rate, axis in zip((k_b, k_c, k_a), np.asarray(theta).T):
        g = np.concatenate([axis, np.cross(position, axis)])
        matrix += rate * np.outer(g, g)
    return matrix


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Return a random proper rotation matrix."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0.0 else -q


def random_body(rng: np.random.Generator, principal: bool = False) -> Body:
    """Return a random body; its principal moments (2 to 3 kg m^2) obey the triangle rule."""
    moments = rng.uniform(2.0, 3.0, 3)
    axes = np.eye(3) if principal else random_rotation(rng)
    return Body(float(rng.uniform(40.0, 200.0)), axes @ np.diag(moments) @ axes.T)


def random_mount(rng: np.random.Generator, name: str, separate_damper: bool = False) -> Mount:
    """Return a random mount below and around the CG, optionally with a separate damper."""
    position = rng.uniform([-0.4, -0.3, -0.25], [0.4, 0.3, 0.05])
    damper = {}
    if separate_damper:
        damper = {'damper_position': position + rng.uniform(-0.1, 0.1, 3),
                  'damper_orientation_deg': rng.uniform(-60.0, 60.0, 3)}
    return Mount(name=name, position=position, orientation_deg=rng.uniform(-60.0, 60.0, 3),
                 stiffness=rng.uniform(1e5, 1e6, 3), damping=rng.uniform(50.0, 2000.0, 3),
                 **damper)


#: Domain offsets the ROS tests use most (module fixtures): ``--foreign-nodes N`` starts a
#: foreign node on the domain each of the first N would be handed first.
FOREIGN_NODE_OFFSETS = (0, 7, 13, 17, 41, 50, 57, 72)


def pytest_addoption(parser: pytest.Parser) -> None:
    """Add ``--foreign-nodes N``: run the suite beside N foreign mount_analysis nodes."""
    parser.addoption('--foreign-nodes', type=int, default=0, metavar='N',
                     help='start N mount_analysis nodes, not under the domain lock, on the '
                          'domains the ROS tests would take first (they must avoid them)')


@pytest.fixture(scope='session', autouse=True)
def foreign_nodes(request: pytest.FixtureRequest) -> Iterator[None]:
    """Start the ``--foreign-nodes`` for the whole session (and stop them with SIGINT)."""
    count = request.config.getoption('--foreign-nodes')
    if count <= 0:
        yield
        return
    from domain_lock import domain_in_use, next_domain
    from rostest_utils import start_node

    nodes = []
    try:
        for offset in FOREIGN_NODE_OFFSETS[:count]:
            domain = next_domain(offset)
            nodes.append(start_node(domain))
            while not domain_in_use(domain):  # its participant is up
                assert nodes[-1].returncode is None, nodes[-1].stderr()
                time.sleep(0.05)
        yield
    finally:
        for node in nodes:
            node.stop()
            node.close()


@pytest.fixture(scope='module', autouse=True)
def ros_domains() -> Iterator[None]:
    """Release the ROS domain ids a test module took (test/domain_lock.py) when it ends."""
    yield
    release_all()


@pytest.fixture
def rng() -> np.random.Generator:
    """Return a seeded random generator (reproducible tests)."""
    return np.random.default_rng(20261213)


@pytest.fixture
def random_system(rng: np.random.Generator) -> Callable[..., MountingSystem]:
    """Return a factory of random mounting systems (positive-definite K, random axes)."""
    def make(mounts: int = 4, damping_model: str = 'mount',
             rayleigh: tuple[float, float] = (0.0, 0.0), separate_dampers: bool = False,
             principal: bool = False) -> MountingSystem:
        return MountingSystem(
            body=random_body(rng, principal),
            mounts=tuple(random_mount(rng, f'm{i + 1}', separate_dampers)
                         for i in range(mounts)),
            torque_axis=np.array([1.0, 0.0, 0.0]),
            damping_model=damping_model, rayleigh=rayleigh)

    return make


@pytest.fixture
def rotation(rng: np.random.Generator) -> Callable[[], np.ndarray]:
    """Return a factory of random proper rotations."""
    return lambda: random_rotation(rng)


@pytest.fixture
def transformed() -> Callable[[MountingSystem, np.ndarray], MountingSystem]:
    """Return :func:`transform_system` (move a whole system by an orthogonal map)."""
    return transform_system


@pytest.fixture
def mirrored() -> Callable[[MountingSystem, int], MountingSystem]:
    """Return :func:`mirror_mounts` (add the mirror images of the mounts)."""
    return mirror_mounts


@pytest.fixture
def rescaled() -> Callable[[MountingSystem, float, float], MountingSystem]:
    """Return :func:`scale_units` (the same system in other consistent units)."""
    return scale_units


@pytest.fixture
def q_transform() -> Callable[[np.ndarray], np.ndarray]:
    """Return :func:`generalised_transform` (the 6x6 map of q of an orthogonal 3x3 map)."""
    return generalised_transform


@pytest.fixture
def reference_element() -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """Return :func:`reference_element_matrix` (element matrix from the strain energy)."""
    return reference_element_matrix


@pytest.fixture
def euler_angles() -> Callable[[np.ndarray], np.ndarray]:
    """Return :func:`euler_angles_deg` (the Eq. (4) angles of a rotation matrix)."""
    return euler_angles_deg


@pytest.fixture
def load_config() -> Callable[[str], Configuration]:
    """Return a loader of the example configs in config/ by stem; skips when one is absent."""
    def load(stem: str) -> Configuration:
        path = CONFIG_DIR / f'{stem}.yaml'
        if not path.is_file():
            pytest.skip(f'{path.name} is not there yet')
        return load_configuration(path)

    return load
