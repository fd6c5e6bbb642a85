import json

import numpy as np
import pytest
from conftest import box_room_scene

from lognav.io.recording import Frame, RecordingError, RecordingWriter, read_recording
from lognav.sim.camera import Camera, CameraConfig, camera_pose


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    scene = box_room_scene(6.0, 4.0)
    cam = Camera(scene, CameraConfig(160, 120))
    folder = tmp_path_factory.mktemp("rec")
    writer = RecordingWriter(folder, cam.config.intrinsics * [[0.25], [0.25], [1]], 160, 120, scene=scene.name)
    frames = []
    for k, yaw in enumerate(np.linspace(0, np.pi, 4)):
        obs = cam.render(camera_pose(3.0, 2.0, yaw))
        frame = Frame(obs.rgb, obs.depth, obs.world_T_cam, 0.1 * k, obs.instance)
        writer.add(frame)
        frames.append(frame)
    writer.close()
    return folder, frames


def test_frames_round_trip(recording):
    folder, frames = recording
    rec = read_recording(folder)
    assert len(rec) == 4 and rec.width == 160 and rec.height == 120
    for i, original in enumerate(frames):
        f = rec.frame(i)
        assert np.array_equal(f.rgb, original.rgb)
        assert np.abs(f.depth - original.depth).max() <= 0.0005 + 1e-6  # millimetre quantisation
        assert np.allclose(f.world_T_cam, original.world_T_cam, atol=1e-6)
        assert np.array_equal(f.masks, original.masks)
    assert json.loads((folder / "meta.json").read_text())["depth_scale"] == 1000.0


def test_broken_recordings_say_what_is_wrong(tmp_path, recording):
    with pytest.raises(RecordingError, match="no meta.json"):
        read_recording(tmp_path)
    folder, _ = recording
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "meta.json").write_text(json.dumps({"format": "lognav-recording", "version": 1, "width": 1, "height": 1,
                                               "intrinsics": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "depth_scale": 1000}))
    (bad / "poses.jsonl").write_text('{"index": 0, "rgb": "rgb/x.png", "depth": "depth/x.png", "world_T_cam": [[1]]}\n')
    with pytest.raises(RecordingError, match="line 1: world_T_cam must be a 4x4"):
        read_recording(bad)
    (bad / "poses.jsonl").write_text(json.dumps({"index": 0, "rgb": "rgb/x.png", "depth": "depth/x.png",
                                                 "world_T_cam": np.eye(4).tolist()}) + "\n")
    with pytest.raises(RecordingError, match="missing"):
        read_recording(bad).frame(0)


def test_a_truncated_or_miscounted_recording_is_refused(tmp_path, recording):
    """Frames missing at the start (poses.jsonl starting at frame 157, as two processes writing one
    folder left it) or a frame count in meta.json that poses.jsonl does not hold are errors."""
    import shutil

    folder, _ = recording
    cut = tmp_path / "cut"
    shutil.copytree(folder, cut)
    lines = (cut / "poses.jsonl").read_text().splitlines()
    (cut / "poses.jsonl").write_text("\n".join(lines[1:]) + "\n")
    with pytest.raises(RecordingError, match="line 1 is frame 1, expected 0"):
        read_recording(cut)
    (cut / "poses.jsonl").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(RecordingError, match=f"'n_frames' is {len(lines)} but poses.jsonl holds {len(lines) - 1}"):
        read_recording(cut)
    meta = json.loads((cut / "meta.json").read_text())
    del meta["n_frames"]
    (cut / "meta.json").write_text(json.dumps(meta))
    assert len(read_recording(cut)) == len(lines) - 1  # no count given: read as it is
