"""The rig's byte protocol and its emulator (flexarm_core.rig): no ROS needed."""

from pathlib import Path

import pytest

from flexarm_core.rig import (Command, crc16, encode_command, encode_sample, FLAG_STALE,
                              FLAG_WATCHDOG, FrameDecoder, RigEmulator, Sample, SeqTracker)
from flexarm_core.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')
# the loop through the bridge: the chapter 5 PD (ts = 1 s) tolerates the realtime latency
LOOP = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')


def test_the_crc_is_ccitt_false_and_frames_round_trip():
    assert crc16(b'123456789') == 0x29B1              # the CRC-16/CCITT-FALSE check value
    s = Sample(7, -12345, 678901, FLAG_WATCHDOG, -2.5)
    dec = FrameDecoder()
    assert dec.feed(encode_sample(s) + encode_command(7, -1.25)) == [s, Command(7, -1.25)]
    assert dec.counters() == {'crc_errors': 0, 'dropped_bytes': 0, 'unknown_types': 0}


def test_the_decoder_survives_split_frames_garbage_and_corruption():
    frames = [Sample(k, k * 3, -k, 0) for k in range(50)]
    stream = b''.join(encode_sample(f) for f in frames)
    bad = bytearray(encode_sample(Sample(999, 1, 1, 0)))
    bad[8] ^= 0x40                                       # one flipped bit in a payload
    data = b'\x00\xf1garbage' + stream[:200] + bytes(bad) + stream[200:]
    dec = FrameDecoder()
    got = []
    for i in range(0, len(data), 7):                     # arbitrary chunking
        got += dec.feed(data[i:i + 7])
    # the frame cut by the corrupted one is lost, every other frame is found, once
    assert got[0] == frames[0] and got[-1] == frames[-1]
    assert Sample(999, 1, 1, 0) not in got
    assert len(got) >= len(frames) - 1 and len(set(got)) == len(got)
    assert dec.crc_errors >= 1 and dec.dropped_bytes > 0


def test_lost_and_repeated_rig_samples_are_counted_across_the_u32_wrap():
    tr = SeqTracker()
    # 12 and 13 lost; then 14 again and 13 late (out of order, not lost)
    assert [tr.update(q) for q in (10, 11, 14, 14, 13)] == [0, 0, 2, 0, 0]
    assert tr.lost == 2 and tr.out_of_order == 2
    wrap = SeqTracker()
    assert [wrap.update(q) for q in (0xFFFFFFFE, 0xFFFFFFFF, 0, 3)] == [0, 0, 0, 2]
    assert wrap.lost == 2 and wrap.out_of_order == 0


def test_non_finite_commands_cannot_be_encoded():
    with pytest.raises(ValueError, match='command.volts'):
        encode_command(1, float('nan'))


def test_the_emulator_is_the_scenario_plant_and_its_firmware_watchdog_zeroes_the_motor():
    sc = load_scenario(SCENARIO)
    emu = RigEmulator(sc, watchdog=0.05)
    dec = FrameDecoder()
    t = 100.0
    emu.receive([Command(0, 1.0)], t)
    for k in range(10):                                # 1 V each sample: the motor turns
        assert dec.feed(emu.sample_frame(t + k * 0.002))[0].flags == 0
        emu.receive([Command(k, 1.0)], t + k * 0.002)
        assert emu.step(t + k * 0.002) == 1.0
    frame = dec.feed(emu.sample_frame(t + 1.0))[0]
    assert frame.flags & FLAG_WATCHDOG                  # 1 s without a command: flagged ...
    assert emu.step(t + 1.0) == 0.0                    # ... and 0 V
    assert emu.guard.watchdog == 1
    # encoder counts are the link-side motor angle in units of the platform's resolution
    res = sc.platform.sensors.encoder_resolution
    assert abs(frame.encoder * res - emu.log['theta_m'][-1]) <= res / 2 + 1e-12
    assert emu.log['theta_m'][-1] > 0
    emu.receive([Command(10, float('inf'))], t + 1.0)
    emu.sample_frame(t + 1.001)
    assert emu.step(t + 1.001) == 0.0 and emu.guard.non_finite == 1


def test_the_firmware_applies_a_command_only_while_it_answers_a_recent_enough_sample():
    # the rig's own age rule, by its own sample counter: a command answering sample j
    # drives sample k while 0 <= k - j <= max_command_age (3 here), then 0 V, flagged; the
    # host's lag (a bridge reading a backlog) cannot make an older one drive the arm
    sc = load_scenario(SCENARIO)
    emu = RigEmulator(sc, watchdog=1.0, max_command_age=3)
    dec = FrameDecoder()
    t = 100.0
    emu.sample_frame(t)
    emu.receive([Command(0, 1.5)], t)
    got, flags = [], []
    for k in range(7):
        got.append(emu.step(t + k * 0.002))
        flags.append(dec.feed(emu.sample_frame(t + (k + 1) * 0.002))[0].flags)
    assert got == [1.5, 1.5, 1.5, 1.5, 0.0, 0.0, 0.0]          # ages 0 1 2 3 | 4 5 6
    assert [bool(f & FLAG_STALE) for f in flags] == [False] * 4 + [True] * 3
    assert emu.stale == 3 and emu.guard.watchdog == 0            # the age, not the watchdog
    emu.receive([Command(20, 1.0)], t + 0.014)                   # a sample not sent yet
    assert emu.step(t + 0.014) == 0.0 and emu.stale == 4
    emu.receive([Command(6, -1.0)], t + 0.014)                   # answers sample 6 at k = 8
    assert emu.step(t + 0.016) == -1.0
    with pytest.raises(ValueError, match='max_command_age'):
        RigEmulator(sc, max_command_age=-1)


def test_each_sample_frame_reports_the_volts_the_rig_held_over_the_interval_it_ends():
    # what drove the rig, by its own clock: a command that arrives after the sample step it
    # answers is applied one interval late, and the frames say so (the host cannot know it)
    sc = load_scenario(SCENARIO)
    emu = RigEmulator(sc, watchdog=0.05)
    dec = FrameDecoder()
    t = 100.0
    assert dec.feed(emu.sample_frame(t))[0].applied == 0.0     # nothing applied yet
    emu.receive([Command(0, 1.0)], t)                          # in time for interval 0
    emu.step(t)
    assert dec.feed(emu.sample_frame(t + 0.002))[0].applied == 1.0
    emu.step(t + 0.002)                                        # the answer to 1 is late
    emu.receive([Command(1, 2.0)], t + 0.003)
    assert dec.feed(emu.sample_frame(t + 0.004))[0].applied == 1.0
    emu.step(t + 0.004)
    assert dec.feed(emu.sample_frame(t + 0.006))[0].applied == 2.0
    v_max = sc.platform.actuator.v_max
    emu.receive([Command(3, 10 * v_max)], t + 0.006)           # beyond the range: clipped
    emu.step(t + 0.006)
    assert dec.feed(emu.sample_frame(t + 0.008))[0].applied == pytest.approx(v_max, rel=1e-7)
    emu.step(t + 1.0)                                          # watchdog: 0 V held
    assert dec.feed(emu.sample_frame(t + 1.002))[0].applied == 0.0
    # the frames agree with the emulator's ground truth, sample by sample (f32 rounding)
    assert emu.log['command'] == pytest.approx([1.0, 1.0, 2.0, v_max, 0.0], rel=1e-7)


def test_the_emulator_runs_on_a_serial_line_nobody_reads_and_loses_the_frames_it_cannot_send():
    # a UART without flow control: the firmware never waits for the host (the old emulator
    # blocked in write() once the pty's buffer was full, then stepped the backlog at once)
    import os
    import threading
    import tty
    from flexarm_core.rig import serve
    emu = RigEmulator(load_scenario(LOOP))
    master, slave = os.openpty()
    tty.setraw(slave)
    out = {}
    th = threading.Thread(target=lambda: out.update(serve(emu, master, 3.0)), daemon=True)
    th.start()
    th.join(60)                                        # 3 s of rig time; generous for load
    try:
        assert not th.is_alive(), 'the emulator blocked on a line nobody reads'
        assert emu.k == 1500                           # every sample of the 3 s was stepped
        assert out['tx_dropped'] > 0            # 1500 x 23 B > a Linux pty's ~20 KB buffer
        # what a host opening the line late finds: at most the buffer, frames decode
        os.set_blocking(slave, False)
        backlog = bytearray()
        while True:
            try:
                chunk = os.read(slave, 65536)
            except BlockingIOError:
                break
            if not chunk:
                break
            backlog += chunk
        frames = FrameDecoder().feed(bytes(backlog))
        assert 0 < len(frames) == 1500 - out['tx_dropped'] and len(backlog) < 1500 * 23
        assert [f.seq for f in frames] == list(range(len(frames)))   # the oldest ones
    finally:
        os.close(slave)
        os.close(master)


def test_a_stalled_emulator_restarts_its_clock_instead_of_stepping_the_backlog():
    import socket
    import time
    from flexarm_core.rig import serve
    emu = RigEmulator(load_scenario(LOOP))
    a, b = socket.socketpair()
    calls = {'n': 0}

    def stall_once() -> bool:                          # the process descheduled for 0.2 s
        calls['n'] += 1
        if calls['n'] == 50:
            time.sleep(0.2)
        return False
    try:
        out = serve(emu, a, 0.3, stall_once)
    finally:
        a.close()
        b.close()
    assert emu.k == 150
    # 0.2 s = 100 samples behind > max_lag (5): counted, not caught up (a busy machine
    # may add stalls of its own, never fewer)
    assert out['overruns'] >= 1
