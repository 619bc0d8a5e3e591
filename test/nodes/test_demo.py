"""bpuav-demo: planner + scenario publisher in one process, the printed plan, the mission-file hook."""
from bpuav_planner.nodes import demo


def test_demo_prints_the_plan_and_writes_a_mission(capsys, tmp_path):
    out_file = tmp_path / 'demo.waypoints'
    assert demo.main(['--evaluations', '3000', '--mission-file', str(out_file)]) == 0
    out = capsys.readouterr().out
    assert 'compromise path: alternative' in out and 'common-Pareto alternatives' in out
    assert 'efficiency:length' in out and 'safety:eco' in out
    assert '4850.0    4850.0     0.0' in out
    assert out_file.read_text().startswith('QGC WPL 110')
