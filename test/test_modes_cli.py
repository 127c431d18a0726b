"""``racket-impact modes`` on simulated tap-test bags: the modes it prints, against the records'
own averaged spectrum (held racket) and against the finite-element eigenvalues of the simulated
frame (freely suspended), and the racket preset it writes, read back by the predictor."""
import json

import numpy as np
import pytest

from racket_impact_ros import cli
from racket_impact_ros.bag.writer import write_session_bag
from racket_impact_ros.config import resolve
from racket_impact_ros.model.predictor import Predictor
from racket_impact_ros.signal.modal_id import tap_records
from racket_impact_ros.sim import load_sim_parameters, sim_frame
from racket_impact_ros.sim.session import SessionPlan, simulate_session

RACKET = 'wood_1980s'


@pytest.fixture(scope='module')
def tap_session():
    return simulate_session(SessionPlan.from_preset('tap_test', seed=4, n_strokes=6), racket=resolve('racket', RACKET))


@pytest.fixture(scope='module')
def tap_bag(tap_session, tmp_path_factory):
    return write_session_bag(tap_session, tmp_path_factory.mktemp('tap') / 'bag', 'mcap')


def _modes(capsys, *args):
    rc = cli.main(['modes', *map(str, args)])
    out, err = capsys.readouterr()
    return rc, out, err


def test_every_mode_sits_on_a_peak_of_the_records_spectrum(tap_bag, tap_session, capsys):
    """The periodogram of the same records (a different estimator: their summed, zero-padded
    power spectra) peaks within 1 % of every identified frequency, inside a +-10 % window."""
    rc, out, err = _modes(capsys, tap_bag, '--racket', RACKET, '--support', 'hand', '--json')
    assert rc == 0, err
    result = json.loads(out)
    assert result['impacts_detected'] == 6 and result['records_used'] == 6
    modes = result['modes']
    assert len(modes) == 3 and all(40.0 < m['frequency_hz'] < 1500.0 for m in modes)
    assert [m['frequency_hz'] for m in modes] == sorted(m['frequency_hz'] for m in modes)
    grip = tap_session.streams['grip']
    onsets = [t['impact_time_ns'] for t in tap_session.truth]
    records, rate, _ = tap_records(grip.times_ns, grip.accel[:, 2].astype(float), onsets)
    nfft = 16 * records[0].shape[0]
    power = sum(np.abs(np.fft.rfft(r * np.hanning(r.shape[0]), nfft)) ** 2 for r in records)
    freqs = np.fft.rfftfreq(nfft, 1.0 / rate)
    for mode in modes:
        f = mode['frequency_hz']
        window = (freqs > 0.9 * f) & (freqs < 1.1 * f)
        peak_hz = float(freqs[window][np.argmax(power[window])])
        assert peak_hz == pytest.approx(f, rel=0.01), (f, peak_hz)
        assert 0.0 < mode['damping_ratio'] < 0.3 and mode['records_seen'] >= 4


def test_the_written_preset_carries_the_modes_into_the_predictor(tap_bag, tmp_path, capsys):
    out_file = tmp_path / 'racket.yaml'
    rc, out, err = _modes(capsys, tap_bag, '--racket', RACKET, '--support', 'hand', '--write-racket', out_file)
    assert rc == 0, err
    printed = [float(line.split()[2]) for line in out.splitlines() if line.strip().startswith('mode ')]
    written = resolve('racket', str(out_file))
    base = resolve('racket', RACKET)
    assert written.name == RACKET and written.mass_kg == base.mass_kg
    assert written.mode_frequency_hz == pytest.approx(printed, abs=0.06)
    assert written.mode_frequency_hz != pytest.approx(base.mode_frequency_hz, abs=1.0)
    # hand-held test: the preset holds modal-test damping, the predictor's held damping is 2.5 x it
    predictor = Predictor(racket=written, ball=resolve('ball'), strings=resolve('strings'), arm=resolve('arm'),
                          layout=resolve('layout'))
    prediction = predictor.predict(ball_speed_in_mps=20.0, racket_speed_mps=10.0, location_m=0.52, support='hand',
                                   waveforms=False)
    held = [m['grip_damping_ratio'] for m in prediction.modes]
    identified = json.loads(_modes(capsys, tap_bag, '--racket', RACKET, '--support', 'hand', '--json')[1])['modes']
    assert held == pytest.approx([m['damping_ratio'] for m in identified], rel=1e-3)


@pytest.mark.parametrize('args, pattern', [(('--modes', '0'), '--modes = 0'),
                                           (('--band', '500', '100'), '--band = 500 100'),
                                           (('--length', '0.001'), '--length = 0.001')])
def test_bad_options_give_one_line(tap_bag, capsys, args, pattern):
    rc, out, err = _modes(capsys, tap_bag, *args)
    assert rc == 2 and out == '' and len(err.strip().splitlines()) == 1 and pattern in err, err


@pytest.fixture(scope='module')
def modal_bag(tmp_path_factory):
    """The paper's modal test: the seed racket freely suspended, slow impacts over the face."""
    session = simulate_session(SessionPlan.from_preset('modal_test', seed=2))
    return write_session_bag(session, tmp_path_factory.mktemp('modal') / 'bag', 'mcap')


def test_a_free_modal_test_gives_the_frames_eigenvalues(modal_bag, tmp_path, capsys):
    """Through the detector and the lab sensor model (noise, 10 kHz bandwidth, 16 bit), the
    identified modes of the freely suspended racket against the eigenvalues of the simulator's
    finite-element beam (the generalised eigenproblem of its stiffness and mass: another
    computation than the time integration that made the bag), and the damping against the frame
    model's stated ratio; written to the preset as identified (modal-test damping)."""
    racket = resolve('racket')
    eigen_hz = sim_frame(racket).bending_modes()[0][2:5]
    damping = load_sim_parameters().frame_for(racket.name).bending_damping_ratio
    out_file = tmp_path / 'racket.yaml'
    rc, out, err = _modes(capsys, modal_bag, '--json', '--write-racket', out_file)
    assert rc == 0, err
    modes = json.loads(out)['modes']
    assert [m['frequency_hz'] for m in modes] == pytest.approx(list(eigen_hz), rel=0.015)
    # the third mode, weakest at the grip, is the least sure (seeds 1-5: 0.0061-0.0072 against 0.006)
    assert [m['damping_ratio'] for m in modes[:2]] == pytest.approx([damping] * 2, rel=0.25)
    assert damping / 1.5 < modes[2]['damping_ratio'] < 1.5 * damping
    written = resolve('racket', str(out_file))
    assert written.mode_damping_ratio == pytest.approx([m['damping_ratio'] for m in modes], abs=1e-5)


def test_a_free_racket_is_not_swung():
    with pytest.raises(ValueError, match='not swung'):
        simulate_session(SessionPlan.from_preset('modal_test', n_strokes=1, racket_angular_velocity_mean_radps=5.0))
    with pytest.raises(ValueError, match="'hand' or 'free'"):
        simulate_session(SessionPlan.from_preset('modal_test', n_strokes=1, support='clamped'))
