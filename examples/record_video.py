"""Records an episode of the wire as an MP4 video with imageio and ffmpeg (Debian packages
python3-imageio and ffmpeg; Gymnasium's RecordVideo needs moviepy, which Debian does not package).

    python3 examples/record_video.py out/episode.mp4                          # a sine push, no policy
    python3 examples/record_video.py out/sac.mp4 --policy CHECKPOINT --goal-index 3   # a trained policy

With --policy, the checkpoint's run configuration and goal-conditioned task are used and the goal is
goal --goal-index of the held-out set (ductile.goal_set("test")); without it, the paper task's grip
follows the sine "A,P,D" of --sine (the goal the same sine makes, so the episode ends on it).
Prints the frame count, the frame size and the final distance to the goal.
"""

import argparse
import math
import os
import sys

import numpy as np

import ductile


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", help="the video file to write (.mp4)")
    p.add_argument("--policy", help="a checkpoint of `ductile train` (goal-conditioned)")
    p.add_argument("--goal-index", type=int, default=0, help="goal of the held-out set, with --policy")
    p.add_argument("--sine", default="0.03,8,3.5", help="without --policy: the sine A,P,D the grip follows")
    p.add_argument("--steps", type=int, default=250, help="control steps to record (at most the episode's)")
    p.add_argument("--fps", type=float, default=0, help="frames per second (default: the control rate)")
    p.add_argument("--size", default="640x480", help="frame size WxH")
    a = p.parse_args(argv)
    try:
        import imageio
    except ImportError:
        sys.exit("record_video: imageio is not installed (Debian: apt-get install python3-imageio ffmpeg)")
    try:
        width, height = (int(v) for v in a.size.split("x"))
    except ValueError:
        sys.exit(f"record_video: --size '{a.size}' is not WxH")
    if a.steps < 1:
        sys.exit("record_video: --steps must be at least 1")

    if a.policy:
        ck = ductile.load_checkpoint(a.policy)
        env = ck.make_env(render_mode="rgb_array", width=width, height=height)
        goals = ductile.goal_set("test")
        obs, _ = env.reset(seed=goals.eval_seed(a.goal_index), options={"goal": goals[a.goal_index]["curvature"]})
        act = lambda o: ck.policy(o.astype(np.float32))  # noqa: E731
    else:
        made = ductile.sine_goal(a.sine)  # the goal `ductile goal --sine` makes, and its actions
        actions, goal = made["actions"], made["curvature"]
        env = ductile.make("WireShape-v0", goal=goal, render_mode="rgb_array", width=width, height=height)
        obs, _ = env.reset(seed=0)
        act = lambda o, k=iter(actions): np.array([next(k, 0.0)])  # noqa: E731
    fps = a.fps or env.metadata["render_fps"]
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    writer = imageio.get_writer(a.out, fps=fps, macro_block_size=1)
    frames, distance = 0, math.nan
    try:
        writer.append_data(env.render())
        frames += 1
        for _ in range(min(a.steps, env.episode_steps)):
            obs, _, terminated, truncated, info = env.step(np.clip(act(obs), -1, 1))
            writer.append_data(env.render())
            frames += 1
            distance = info["distance"]
            if terminated or truncated:
                break
    finally:
        writer.close()
        env.close()
    print(f"{a.out}: {frames} frames of {width}x{height} at {fps:g} fps, final L = {distance:.4f}")


if __name__ == "__main__":
    main()
