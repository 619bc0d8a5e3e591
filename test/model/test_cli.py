"""bpuav-evaluate (bpuav_planner.model.cli)."""
import json

from bpuav_planner.model.cli import main


def test_default_run_prints_the_objectives(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "scenario 'paper'" in out and 'appendix_B' in out and 'length=' in out


def test_json_output_with_user_objectives(capsys):
    assert main(['--preset', 'test', '--objectives', 'length+height,distance;fatal,noise',
                 '--random', '2', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['objectives'] == ['length+height', 'distance', 'fatal', 'noise']
    assert [r['vector'] for r in doc['rows']][-2:] == ['random0', 'random1']
    assert all(len(r['F']) == 4 for r in doc['rows'])


def test_bad_input_exits_with_2_and_names_the_field(capsys):
    assert main(['--case', '9']) == 2
    assert 'case:' in capsys.readouterr().err
    assert main(['--scenario', 'missing.npz']) == 2
