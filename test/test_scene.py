"""
The 3-D scene without ROS: box from inertia, elastic centre, poses, mode motions, ``animate``.

Expected values come from first principles: the inertia of a uniform box, the response to a
force through a point (K^-1 [f; e x f]), cross products for point motion.
"""

import json
from pathlib import Path

from mount_analysis.analysis import analyse
from mount_analysis.cli import main as cli
from mount_analysis.model import Body, Mount, MountingSystem
from mount_analysis.output.animation import animation_displacements, frame_data, motions
from mount_analysis.output.scene import body_pose, box_size, build_scene, elastic_centre
from mount_analysis.output.scene import mode_motion, principal_axes
from mount_analysis.params import configuration_from_parameters, GLOBAL_PARAMETERS
from mount_analysis.params import load_configuration
from mount_analysis.params import load_parameters_file, ParameterError
import numpy as np
from PIL import Image
import pytest
from reference_model import with_mount
from scipy.spatial.transform import Rotation
import yaml

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
DECOUPLED = CONFIG_DIR / 'focalized_decoupled.yaml'
HYDRAULIC = CONFIG_DIR / 'focalized_hydraulic.yaml'


def box_inertia(mass, sides):
    """Return the principal moments of a uniform box: m (b^2 + c^2) / 12, ..."""
    a, b, c = sides
    return mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])


def test_box_from_inertia_has_the_same_mass_and_principal_moments():
    rotation = Rotation.from_euler('xyz', [20, -35, 50], degrees=True).as_matrix()
    sides = np.array([0.7, 0.5, 0.3])
    inertia = rotation @ np.diag(box_inertia(80.0, sides)) @ rotation.T
    moments, axes = principal_axes(inertia)
    np.testing.assert_allclose(box_inertia(80.0, box_size(80.0, moments)), moments, rtol=1e-12)
    np.testing.assert_allclose(np.sort(box_size(80.0, moments)), np.sort(sides), rtol=1e-12)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    np.testing.assert_allclose(np.abs(axes.T @ rotation) @ np.ones(3), np.ones(3), atol=1e-9)


def symmetric_system(centre, tilt_deg=0.0):
    """Return four identical mounts at the corners of a rectangle around ``centre``."""
    offsets = [(0.3, 0.2, 0.05), (0.3, -0.2, -0.05), (-0.3, 0.2, -0.05), (-0.3, -0.2, 0.05)]
    mounts = tuple(Mount(f'm{i}', np.asarray(centre) + offset,
                         np.array([tilt_deg * (1 if i % 2 else -1), 0.0, 0.0]),
                         np.array([3e5, 1e5, 8e4]))
                   for i, offset in enumerate(offsets))
    return MountingSystem(Body(60.0, np.diag([2.0, 3.0, 3.5])), mounts)


@pytest.mark.parametrize('where', [[0.1, -0.05, 0.2], [0.0, 0.0, 0.0]])
def test_elastic_centre_is_where_a_force_gives_pure_translation(where):
    system = symmetric_system(where)
    stiffness = system.matrices().K
    centre = elastic_centre(stiffness, 0.5)
    assert centre is not None
    np.testing.assert_allclose(centre, where, atol=1e-12)
    for force in np.eye(3):
        q = np.linalg.solve(stiffness, np.concatenate([force, np.cross(centre, force)]))
        assert np.abs(q[3:]).max() < 1e-12 * np.abs(q[:3]).max()


def test_no_elastic_centre_when_no_point_decouples():
    system = symmetric_system([0.1, -0.05, 0.2], tilt_deg=35.0)
    system = with_mount(system, 0, stiffness=np.array([6e5, 1e5, 2e4]))
    stiffness = system.matrices().K
    assert elastic_centre(stiffness, 0.5) is None
    # Independent check: for the best point e, some force through e still turns the body.
    lever = np.linalg.solve(stiffness[:3, :3], stiffness[:3, 3:])
    e = 0.5 * np.array([lever[1, 2] - lever[2, 1], lever[2, 0] - lever[0, 2],
                        lever[0, 1] - lever[1, 0]])
    turns = [np.abs(np.linalg.solve(stiffness, np.concatenate([f, np.cross(e, f)]))[3:]).max()
             for f in np.eye(3)]
    assert max(turns) > 1e-3 * np.abs(np.linalg.solve(stiffness[:3, :3], np.eye(3))).max()


def test_scene_mounts_tra_and_status_come_from_the_model():
    config = load_configuration(HYDRAULIC)
    analysis = analyse(config)
    scene = build_scene(analysis)
    assert scene.fixed_frame == 'chassis' and not scene.decoupled
    for mount, element in zip(config.system.mounts, scene.mounts):
        np.testing.assert_array_equal(element.position, mount.position)
        theta, phi, psi = np.radians(mount.orientation_deg)
        # Third column of Eq. (4).
        expected = [np.sin(theta) * np.sin(psi) - np.cos(theta) * np.sin(phi) * np.cos(psi),
                    np.sin(theta) * np.cos(psi) + np.cos(theta) * np.sin(phi) * np.sin(psi),
                    np.cos(theta) * np.cos(phi)]
        np.testing.assert_allclose(element.axis, expected, atol=1e-15)
    torque_axis = config.system.torque_axis
    expected = np.linalg.solve(config.system.body.inertia, torque_axis)
    np.testing.assert_allclose(scene.tra_axis, expected / np.linalg.norm(expected))
    assert build_scene(analyse(load_configuration(DECOUPLED))).decoupled


def test_dampers_elsewhere_are_drawn_and_body_size_can_be_given():
    flat = load_parameters_file(DECOUPLED)
    flat['visualization.body_size'] = [0.6, 0.5, 0.4]
    config = configuration_from_parameters(flat)
    scene = build_scene(analyse(config))
    np.testing.assert_array_equal(scene.body_size, [0.6, 0.5, 0.4])
    placed = [m for m in config.system.mounts if m.damper_position is not None]
    assert [d.name for d in scene.dampers] == [m.name for m in placed] and placed
    for damper, mount in zip(scene.dampers, placed):
        np.testing.assert_array_equal(damper.position, mount.damper_position)


@pytest.mark.parametrize('name, value', [
    ('visualization.rate_hz', -1.0), ('visualization.scale', -2.0),
    ('visualization.body_size', [0.5, 0.4]), ('visualization.body_size', [0.5, 0.0, 0.3]),
    ('visualization.mode', 7), ('visualization.mode', -7), ('visualization.time_scale', 0.0),
    ('visualization.fixed_frame', ''), ('visualization.mode', 1.5)])
def test_bad_visualization_settings_are_rejected(name, value):
    flat = load_parameters_file(DECOUPLED)
    flat[name] = value
    with pytest.raises(ParameterError, match=name.replace('.', r'\.')):
        configuration_from_parameters(flat)


def test_small_displacement_moves_box_corners_by_the_point_transfer():
    scene = build_scene(analyse(load_configuration(HYDRAULIC)))
    q = 1e-7 * np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0])
    rest = body_pose(scene, np.zeros(6)).corners(scene.body_size)
    moved = body_pose(scene, q).corners(scene.body_size)
    expected = q[:3] + np.cross(q[3:], rest)
    np.testing.assert_allclose(moved - rest, expected, atol=1e-13)


@pytest.mark.parametrize('mode', [1, 4, -3])
def test_mode_motion_is_the_shape_times_a_sine_of_the_slowed_frequency(mode):
    analysis = analyse(load_configuration(HYDRAULIC))
    scene = build_scene(analysis)
    motion = mode_motion(analysis, scene, mode, time_scale=8.0)
    index = abs(mode) - 1
    if mode > 0:
        shape = analysis.undamped.shapes[0, :, index]
        frequency = analysis.undamped.frequency_hz[0, index]
        for t in (0.0, 0.07, 0.31):
            np.testing.assert_allclose(
                motion.displacement(t),
                motion.amplitude * shape * np.sin(2 * np.pi * frequency * t / 8.0),
                atol=1e-14)
    else:
        frequency = analysis.damped.natural_frequency_hz[0, index]
    period = 8.0 / frequency
    np.testing.assert_allclose(motion.displacement(0.13 + period), motion.displacement(0.13),
                               atol=1e-12)
    # The largest motion of a mount point or the CG over a period is 15 % of the box's
    # largest side (for a complex shape, whose points do not peak together, at most that).
    times = np.linspace(0.0, period, 721)
    points = [np.zeros(3)] + [m.position for m in scene.mounts]
    largest = max(np.linalg.norm(q[:3] + np.cross(q[3:], point))
                  for t in times for q in [motion.displacement(t)] for point in points)
    if mode > 0:
        assert largest == pytest.approx(0.15 * scene.body_size.max(), rel=1e-4)
    else:
        assert 0.05 * scene.body_size.max() < largest <= 0.15 * scene.body_size.max()


def test_animation_frames_show_the_mounts_and_differ():
    analysis = analyse(load_configuration(DECOUPLED))
    scene, (motion,) = motions(analysis, [2])
    series = animation_displacements(motion, 12)
    frames = [frame_data(scene, q) for q in series]
    first = frames[0]
    assert first.mount_names == tuple(analysis.config.system.mount_names)
    for segment, mount in zip(first.mounts, analysis.config.system.mounts):
        np.testing.assert_allclose(segment.mean(axis=0), mount.position, atol=1e-15)
    boxes = np.array([f.box for f in frames])
    # q = A u sin(2 pi k / 12): consecutive frames differ, and frame 3 is the largest swing.
    assert all(np.abs(boxes[k + 1] - boxes[k]).max() > 1e-3 for k in range(11))
    swing = np.abs(boxes - boxes[0]).max(axis=(1, 2))
    assert int(np.argmax(swing)) in (3, 9)


def run(capsys, *args):
    """Run the CLI; return (status, stdout, stderr)."""
    status = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return status, out, err


def test_animate_writes_a_gif_of_one_mode_and_of_all_six(capsys, tmp_path):
    gif = tmp_path / 'mode.gif'
    status, out, err = run(capsys, 'animate', DECOUPLED, '--mode', '3', '--damped', '--out',
                           gif, '--frames', '5')
    assert status == 0, err
    assert 'mode 3 (complex)' in out
    with Image.open(gif) as image:
        assert image.format == 'GIF' and image.n_frames == 5
    grid = tmp_path / 'all.gif'
    status, out, err = run(capsys, 'animate', DECOUPLED, '--all', '--out', grid,
                           '--frames', '3')
    assert status == 0, err
    assert [line.split(' (')[0] for line in out.splitlines()[:6]] == [
        f'mode {n}' for n in range(1, 7)]
    with Image.open(grid) as image:
        assert image.n_frames == 3


def test_animate_bad_input_is_one_line(capsys, tmp_path):
    status, _, err = run(capsys, 'animate', DECOUPLED, '--mode', '0', '--out',
                         tmp_path / 'x.gif')
    assert status == 2 and '--mode' in err and len(err.strip().splitlines()) == 1
    status, _, err = run(capsys, 'animate', DECOUPLED, '--mode', '1', '--out',
                         tmp_path / 'missing' / 'x.gif', '--frames', '2')
    assert status == 2 and '--out' in err


def test_rviz_and_foxglove_configurations_show_the_node_topics():
    default_frame = next(spec.default for spec in GLOBAL_PARAMETERS
                         if spec.name == 'visualization.fixed_frame')
    rviz = yaml.safe_load((CONFIG_DIR / 'mount_analysis.rviz').read_text())
    manager = rviz['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == default_frame
    displays = {d['Class']: d for d in manager['Displays']}
    topic = displays['rviz_default_plugins/MarkerArray']['Topic']
    assert topic['Value'] == '/mount_analysis/markers'
    assert topic['Durability Policy'] == 'Transient Local'
    layout = json.loads((CONFIG_DIR / 'foxglove_layout.json').read_text())
    panels = layout['configById']
    three_d = next(config for key, config in panels.items() if key.startswith('3D!'))
    assert three_d['followTf'] == default_frame
    assert three_d['topics']['/mount_analysis/markers']['visible']
    paths = [p['value'] for key, config in panels.items() if key.startswith('Plot!')
             for p in config['paths']]
    assert any(p.startswith('/mount_analysis/response.position') for p in paths)
    assert any(p.startswith('/mount_analysis/mounts/') for p in paths)
    assert any(config.get('topicToRender') == '/diagnostics' for config in panels.values())
    shown = json.dumps(layout['layout'])
    assert all(key in shown for key in panels)
