"""The installed import names: train/, policies/ and configs/ live under ebvs_gym, so a user's
own modules of those names, common in research code, neither shadow them nor are shadowed."""

import subprocess
import sys

USER_FILES = {
    "configs/__init__.py": "USERS = 'configs'\n",
    "train.py": "USERS = 'train'\n",
    "policies.py": "USERS = 'policies'\n",
}


def test_programs_run_beside_a_users_train_policies_and_configs(tmp_path):
    for name, text in USER_FILES.items():
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text(text)
    check = (
        "import train, policies, configs\n"
        "assert (train.USERS, policies.USERS, configs.USERS) == ('train', 'policies', 'configs')\n"
        "from ebvs_gym.envs.config import load_env_config\n"
        "from ebvs_gym.train.agents import load_policy\n"
        "assert load_env_config('v1').control_period_s == 0.1\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", check], cwd=tmp_path, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    evaluation = [
        sys.executable, "-m", "ebvs_gym.train.evaluate", "--policy", "ebvs",
        "--env", "ebvs_gym/EBVSReach-v1", "--episodes", "1", "--shape", "triangle",
        "--max-episode-steps", "3", "--out", str(tmp_path / "out"),
    ]  # fmt: skip
    run = subprocess.run(evaluation, cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "out" / "summary.json").exists()


def test_every_console_script_answers_help():
    """Each installed console script of the package imports and prints its help."""
    from importlib.metadata import entry_points

    scripts = [e for e in entry_points(group="console_scripts") if e.name.startswith("ebvs-")]
    assert "ebvs-calibrate" in {e.name for e in scripts}
    for script in scripts:
        assert callable(script.load()), script.name
        run = subprocess.run(
            [sys.executable, "-m", script.module, "--help"], capture_output=True, text=True
        )
        assert run.returncode == 0 and "usage" in run.stdout, (script.name, run.stderr)
