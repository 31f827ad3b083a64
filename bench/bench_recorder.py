"""
Benchmark of the MCAP recorder: sustained messages per second and bytes per message.

JointState-sized messages (the node's ``~/response``: six joints, about 200 bytes of CDR) are
serialized beforehand, then written as fast as possible by

- ``McapRecorder`` (256 KiB zstd chunks flushed to the OS, at most 1 s old, with message and
  metadata indexes, thread lock), and
- the baseline, the plain ``mcap`` Writer with its default settings (1 MiB zstd chunks, all
  indexes, no flushing), measured in the same run,

each timed from the first write to the closed file, best of ``--repeat`` rounds in which the
two writers take turns.  Reading the
recorder's file back with ``read_log``, and decoding messages with ``mcap_ros2``, are timed
too.

Usage: ``python bench/bench_recorder.py --messages 200000``
"""

import argparse
import os
from pathlib import Path
import struct
import tempfile
import time
from typing import Callable

from benchtools import BenchRun
from mcap.writer import Writer
from mount_analysis.logs.reader import read_log
from mount_analysis.logs.writer import McapRecorder
from mount_analysis.logs.schemas import message_definition

JOINTS = 'sensor_msgs/msg/JointState'
NAMES = ['x', 'y', 'z', 'theta_x', 'theta_y', 'theta_z']


def joint_state_cdr(i: int) -> bytes:
    """Return the CDR bytes of a JointState with six joints whose values change with ``i``."""
    body = bytearray(struct.pack('<iI', i // 1000, (i % 1000) * 1_000_000))
    body += struct.pack('<I', 5) + b'body\0'
    body += b'\0' * (-len(body) % 4) + struct.pack('<I', len(NAMES))
    for name in NAMES:
        body += b'\0' * (-len(body) % 4) + struct.pack('<I', len(name) + 1) + name.encode() + b'\0'
    for scale in (1e-3, 1e-2, 10.0):
        body += b'\0' * (-len(body) % 4) + struct.pack('<I', 6)
        body += b'\0' * (-len(body) % 8)
        body += struct.pack('<6d', *(scale * (i + k) * 0.37 for k in range(6)))
    return b'\0\x01\0\0' + bytes(body)


def record_with_recorder(path: str, payloads: list[bytes], t0: int) -> None:
    """Write the payloads with McapRecorder (its defaults)."""
    with McapRecorder(path) as recorder:
        channel = recorder.add_channel('/mount_analysis/response', JOINTS)
        write = recorder.write
        for i, data in enumerate(payloads):
            stamp = t0 + i * 1_000_000
            write(channel, data, stamp, stamp)


def record_with_baseline(path: str, payloads: list[bytes], t0: int) -> None:
    """Write the payloads with the plain mcap Writer and its default settings."""
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='baseline')
        schema = writer.register_schema(JOINTS, 'ros2msg', message_definition(JOINTS).encode())
        channel = writer.register_channel('/mount_analysis/response', 'cdr', schema)
        add = writer.add_message
        for i, data in enumerate(payloads):
            stamp = t0 + i * 1_000_000
            add(channel, stamp, data, stamp)
        writer.finish()


def best_times(functions: list[Callable[[], None]], repeat: int) -> list[float]:
    """
    Return the shortest wall time of each function over ``repeat`` rounds, seconds.

    The functions run in turn within each round, so that a load from elsewhere on the machine
    slows them alike.
    """
    best = [float('inf')] * len(functions)
    for _ in range(repeat):
        for k, function in enumerate(functions):
            start = time.perf_counter()
            function()
            best[k] = min(best[k], time.perf_counter() - start)
    return best


def main() -> None:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--messages', type=int, default=200_000, help='messages per run')
    parser.add_argument('--repeat', type=int, default=5,
                        help='rounds of both writers (best kept)')
    parser.add_argument('--dir', default=None, help='directory for the files (default: temp)')
    args = parser.parse_args()

    run = BenchRun(__file__)
    payloads = [joint_state_cdr(i) for i in range(args.messages)]
    payload = sum(map(len, payloads)) / len(payloads)
    t0 = time.time_ns()
    with tempfile.TemporaryDirectory(dir=args.dir) as directory:
        ours = str(Path(directory, 'recorder.mcap'))
        base = str(Path(directory, 'baseline.mcap'))
        t_ours, t_base = best_times([lambda: record_with_recorder(ours, payloads, t0),
                                     lambda: record_with_baseline(base, payloads, t0)],
                                    args.repeat)
        [t_read] = best_times([lambda: read_log(ours)], 1)
        size_ours, size_base = os.path.getsize(ours), os.path.getsize(base)
        log = read_log(ours)
        assert log.message_count == args.messages and not log.truncated and not log.problems
        sample = log.messages['/mount_analysis/response'][:20_000]
        [t_decode] = best_times([lambda: [message.decode() for message in sample]], 1)

    n = args.messages
    print(f'MCAP recorder benchmark: {n} JointState messages of {payload:.0f} B CDR '
          f'(6 joints), best of {args.repeat}')
    print(f'{"writer":<34}{"msg/s":>12}{"us/msg":>9}{"B/msg":>8}{"file MB":>9}')
    for name, seconds, size in (('McapRecorder (256 KiB, 1 s, zstd)', t_ours, size_ours),
                                ('baseline mcap Writer (defaults)', t_base, size_base)):
        print(f'{name:<34}{n / seconds:>12,.0f}{1e6 * seconds / n:>9.2f}{size / n:>8.1f}'
              f'{size / 1e6:>9.2f}')
    print(f'ratio recorder/baseline: rate {t_base / t_ours:.2f}x, '
          f'bytes per message {size_ours / size_base:.2f}x')
    print(f'read_log of the recorder file (no decoding): {n / t_read:,.0f} msg/s; '
          f'decoding with mcap_ros2: {len(sample) / t_decode:,.0f} msg/s')
    run.figures.update(messages=n, recorder_s=t_ours, baseline_s=t_base, recorder_bytes=size_ours,
                       baseline_bytes=size_base, read_s=t_read, decoded=len(sample),
                       decode_s=t_decode)
    run.write()


if __name__ == '__main__':
    main()
