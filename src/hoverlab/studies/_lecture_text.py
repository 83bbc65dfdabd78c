"""The lectures' sections built from the studies' stored numbers, so the text and the results cannot drift.

``python -m hoverlab.studies`` runs the studies, stores their JSON next to the figures and (re)writes these
sections at the end of ``Lectures/Lec05_LQR/README.md`` and ``Lectures/Lec01_Robotics/README.md``; the tests
check that the text is this rendering of the stored results.
"""

from __future__ import annotations

import math
import pathlib

from ._plugin_levels import HOVER_START, PluginConfig
from ._reality_gap import PLANT_HZ, START, RealityGapConfig
from ._roa import ROAConfig
from ._vehicle import _delay_ticks

LEC05 = "## Vá giới hạn của LQR"
LEC01 = "## Đo: mức cắm policy và khoảng cách thực tế (sim-to-real)"


def _pct(v):
    return f"{100 * v:.0f} %"


def _start(a):
    tilt = f"nghiêng {a['tilt_rad']:g} rad" if a["tilt_rad"] else "không nghiêng"
    return f"{tilt}, lệch ngang {a['offset_m']:g} m"


def _back(a, name):
    return "về được" if a["recovered"][name] else "không về được"


def _vec(v):
    return ", ".join(f"{x:g}".replace("-", "−") for x in v)


def _latency(seconds):
    """A latency as the reality-gap loop simulates it (a whole number of its periods), in ms."""
    return 1e3 * _delay_ticks(seconds, PLANT_HZ) / PLANT_HZ


def _rounded(vehicle):
    """A sentence for each latency of ``vehicle`` that the loop rounds to a whole number of periods."""
    out = []
    for what, name in (("trễ đo", "sensing_latency"), ("trễ chấp hành", "actuation_latency")):
        given, ticks = getattr(vehicle, name), _delay_ticks(getattr(vehicle, name), PLANT_HZ)
        if abs(ticks / PLANT_HZ - given) > 1e-12:
            out.append(f" {what.capitalize()} {1e3 * given:g} ms của `RealisticVehicle.{name}` được vòng {PLANT_HZ:g} Hz "
                       f"làm tròn thành {ticks} chu kỳ, tức {1e3 * ticks / PLANT_HZ:g} ms.")
    return "".join(out)


def _lec05(docs):
    p, d, g = docs["lec05_roa_planar.json"], docs["lec05_roa_3d.json"], docs["lec05_reality_gap.json"]
    fp, fd = p["fraction_recovered"], d["fraction_recovered"]
    pk = p["peak_command_over_limit"]
    a, a3 = p["aggressive"], d["aggressive"]
    n_p = len(p["tilts_rad"]) * len(p["offsets_m"])
    n_d = len(d["tilts_rad"]) * len(d["offsets_m"])
    ms = p["mpc_stats"]
    cp = p["median_cost_common"]
    rc, gc = ROAConfig(), RealityGapConfig()
    v = gc.vehicle
    lat_s, lat_a = _latency(v.sensing_latency), _latency(v.actuation_latency)
    # the MPC's peak is over f_max only by the QP tolerance, which varies between runs: quote it at 0.1 %
    over = max(math.ceil(1000 * (pk["mpc"] - 1.0)) / 10, 0.1)
    return f"""{LEC05}

Ba giới hạn ở mục 3.4, đo bằng `hoverlab.studies` (chạy lại cả ba: `python -m hoverlab.studies`; riêng
khoảng cách thực tế của Lab 1 còn có CLI `hoverlab realitygap`). Ba cách vá đều chạy được:
`hoverlab.control.GainScheduled` (gain LQR thiết kế tại một lưới góc nghiêng rồi nội suy),
`hoverlab.control.MPC` (QP thưa giải bằng OSQP, ràng buộc lực rotor `[0, f_max]` và góc nghiêng, warm-start,
cost cuối = `P` của LQR, nên khi trên cả tầm dự báo không ràng buộc nào bị chạm tới thì MPC *chính là* LQR),
và chỉnh lại gain trên các xe ngẫu nhiên thực tế. Hai cách đầu cũng là policy baseline cho các môi trường phi
tuyến ở mức `motors` (trên `PlanarHoverLQ-v0`, `QuadHoverLQ-v0` thì dùng `lqr_policy`): `hoverlab.rl.scheduled_policy(env)`,
`hoverlab.rl.mpc_policy(env)` (mặc định chỉ có ràng buộc lực rotor; giới hạn góc nghiêng thì thêm `tilt_max=`).

### Miền hút: LQR + bão hòa, gain scheduling, MPC

Lưới góc nghiêng ban đầu × lệch ngang ban đầu, bay {rc.T:g} s, cả ba controller chạy {rc.rate_hz:g} Hz (MPC
dự báo {rc.horizon} bước = {rc.horizon / rc.rate_hz:g} s, giới hạn góc nghiêng {rc.mpc_tilt_max:g} rad; xe 3D: giới hạn đó
đặt trên từng thành phần nghiêng `r_x`, `r_y` của rotation vector); "về hover" =
lúc kết thúc cách đích < 0.1 m và nghiêng < 0.1 rad, và không lúc nào tụt quá 1 m dưới độ cao đích.

| xe | số điểm | LQR + bão hòa | gain scheduling | MPC (ràng buộc lực + góc nghiêng) |
|---|---|---|---|---|
| phẳng | {n_p} | {_pct(fp['lqr'])} | {_pct(fp['scheduled'])} | {_pct(fp['mpc'])} |
| 3D | {n_d} | {_pct(fd['lqr'])} | {_pct(fd['scheduled'])} | {_pct(fd['mpc'])} |

Lực rotor *lệnh* lớn nhất trên xe phẳng: LQR {pk['lqr']:.3g}× `f_max`, gain scheduling {pk['scheduled']:.3g}×, MPC
{pk['mpc']:.3f}× (MPC giữ lệnh trong `[0, f_max]` tới dung sai của bộ giải QP: vượt không quá {over:g} %). Trên các điểm cả
ba cùng về được (xe phẳng), cost trung vị (`∫(xᵀQx + ΔuᵀRΔu) dt` trong {rc.T:g} s bay, `Q, R` Bryson) là
{cp['lqr']:.3g} s (LQR), {cp['scheduled']:.3g} s (scheduling), {cp['mpc']:.3g} s (MPC). Trên xe phẳng MPC chuyển sang
LQR bão hòa ở {ms['fallbacks']} trên {ms['steps']} bước (QP vô nghiệm vì xe xuất phát đã nghiêng quá giới hạn
{rc.mpc_tilt_max:g} rad) — được đếm và ghi vào log (`mpc_fallbacks`), không bao giờ im lặng.

Trường hợp khó (xe phẳng): xuất phát {_start(a)} — LQR + bão hòa
{_back(a, 'lqr')} (nó đòi {a['peak_command_over_limit']['lqr']:.3g}× `f_max`
và nghiêng quá mức), gain scheduling {_back(a, 'scheduled')}, MPC {_back(a, 'mpc')}. Xe 3D, xuất phát
{_start(a3)}: LQR + bão hòa {_back(a3, 'lqr')}, gain scheduling {_back(a3, 'scheduled')}, MPC
{_back(a3, 'mpc')}.

![miền hút, xe phẳng](figures/lec05_roa_planar.png)
![miền hút, xe 3D](figures/lec05_roa_3d.png)

### Khoảng cách thực tế của Lab 1

Gain LQR mà `hoverlab export` xuất cho Crazyflie (LQR rời rạc cho vòng {gc.rate_hz:g} Hz mặc định, §3.4),
bay {gc.T:g} s từ `({_vec(START[:3])})` m lệch khỏi điểm hover, trên mô hình danh nghĩa rồi trên {gc.vehicles} xe
"thực tế" (motor quán tính bậc nhất, hằng số thời gian {1e3 * v.motor_tau:g} ms, trễ đo {lat_s:g} ms + trễ chấp
hành {lat_a:g} ms, PWM {v.pwm_bits} bit qua đường cong PWM→lực phi tuyến, mỗi motor lệch ngẫu nhiên
(σ = {100 * v.curve_scale_std:g} %), pin sụt, nhiễu và bias cảm biến, khối lượng
±{100 * v.mass_spread:g} %).{_rounded(v)} Cost = `∫(eᵀQe + ΔuᵀRΔu) dt` (`e`: sai lệch state khỏi hover, `Δu`: lực
rotor lệch khỏi lực hover danh nghĩa; `Q, R` Bryson của export, trước khi tăng `R`), trung bình trên các xe; RMS
vị trí tính trên nửa sau chuyến bay (`t ≥ {gc.T / 2:g}` s):

| | cost [s] | RMS vị trí [mm] |
|---|---|---|
| mô hình danh nghĩa | {g['nominal_cost']:.3g} | {1e3 * g['nominal_rms_m']:.0f} |
| xe thực tế (bộ kiểm tra), gain xuất ra | {g['realistic_cost']:.3g} | {1e3 * g['realistic_rms_m']:.0f} |
| xe thực tế (bộ kiểm tra), gain chỉnh lại | {g['retuned_cost']:.3g} | {1e3 * g['retuned_rms_m']:.0f} |

Với gain "tối ưu" này cost tăng ×{g['degradation']:.2f}. Chỉnh lại (trong `Q` Bryson, biên vị trí nhân
{g['retune']['position_scale']:g}; `R` được tăng lại như export làm, cho tới khi motor cung cấp nổi gain trên cùng hộp
`x_max` (chưa nhân) của export; rồi `R` đã tăng đó nhân {g['retune']['R_scale']:g}: ứng viên tốt nhất trong lưới
{len(gc.R_scales)} × {len(gc.position_scales)}, chọn trên một bộ xe ngẫu nhiên khác) lấy lại
{_pct(g['recovered_share'])} phần mất trên bộ kiểm tra. Phần lớn mất mát là sai trim (khối lượng, đường cong lực):
gain xuất ra được thiết kế với R đã tăng (để motor không bão hòa), nên vị trí "mềm" và sai số xác lập lớn.

![khoảng cách thực tế](figures/lec05_reality_gap.png)

### Đáp án có số cho câu 4 của checklist

*Ba giới hạn của LQR và hướng vá?*
1. **Chỉ đúng quanh điểm tuyến tính hóa** → gain scheduling: trên xe 3D miền hút tăng từ {_pct(fd['lqr'])}
   lên {_pct(fd['scheduled'])} (xe phẳng: {_pct(fp['lqr'])} → {_pct(fp['scheduled'])}), vì gain ở góc nghiêng
   biết rằng lực đẩy nghiêng cũng đẩy ngang.
2. **Không thấy ràng buộc cứng** → MPC (xe phẳng): lệnh trong `[0, f_max]` tới dung sai của QP ({pk['mpc']:.3f}× so
   với {pk['lqr']:.3g}× của LQR), và điểm xuất phát {_start(a)} mà LQR làm rơi thì MPC đưa về.
3. **Chỉ tốt bằng mô hình** → chỉnh lại cho bền vững trên các xe ngẫu nhiên: cost ×{g['degradation']:.2f} trên xe
   thực tế, chỉnh lại lấy lại {_pct(g['recovered_share'])}; residual RL là bước tiếp theo.
"""


def _lec01(docs):
    d = docs["lec01_plugin_levels.json"]
    rows = ["| nhiệm vụ | mức cắm | RMS danh nghĩa [mm] | RMS xe thực tế [mm] | tỉ lệ |", "|---|---|---|---|---|"]
    for task, levels in d["rms_m"].items():
        for lv, (nom, real) in levels.items():
            rows.append(f"| {task} | {lv} | {1e3 * nom:.1f} | {1e3 * real:.1f} | ×{real / nom:.2f} |")
    table = "\n".join(rows)
    risky = ", ".join(f"{task}: **{lv}**" for task, lv in d["riskiest"].items())
    cfg = PluginConfig()
    start = ", ".join(f"{v:g}".replace("-", "−") for v in HOVER_START)
    spread = f"{100 * cfg.vehicle.mass_spread:.0f} %"
    return f"""{LEC01}

Câu 3 của checklist, đo bằng `hoverlab.studies.plugin_levels` trên quadrotor 3D (Crazyflie), {cfg.T:g} s bay,
RMS sai lệch tính trên `t ≥ {cfg.settle:g}` s: cùng nhiệm vụ hover (xuất phát lệch `({start})` m khỏi điểm hover) và bám
đường tròn (bán kính {cfg.radius:g} m, chu kỳ {cfg.period:g} s), giải bằng policy baseline của từng mức —
waypoint (10 Hz, cascade PID của firmware bên dưới), attitude (bộ điều khiển vị trí 50 Hz, vòng attitude
500 Hz bên dưới), motors (LQR 100 Hz xuất thẳng lực rotor) — trên mô hình danh nghĩa rồi trên xe "thực tế"
của Lec 5 (motor quán tính bậc nhất, trễ đo/chấp hành, PWM {cfg.vehicle.pwm_bits} bit qua đường cong PWM→lực lệch
theo từng motor, pin sụt, nhiễu/bias, khối lượng ±{spread}; {cfg.vehicles} xe).

{table}

Mức cắm suy giảm nhiều nhất: {risky}. Policy ở mức motor phải tự gánh quán tính bậc nhất của motor, các trễ,
đường cong PWM và pin sụt ở 100 Hz; ở mức attitude và waypoint vòng attitude 500 Hz của firmware hấp thụ phần
lớn. Phần còn lại ở mọi mức là sai trim (khối lượng, lực): LQR ở mức motors không có khâu I nên không xóa được
nó; ở hai mức kia khâu I của PID vị trí chỉ xóa dần nó (cực chậm nhất của vòng vị trí ở `s = −1` 1/s).

![mức cắm](figures/lec01_plugin_levels.png)
"""


def render(section: str, docs: dict) -> str:
    """The section ``section`` (one of :data:`LEC05`, :data:`LEC01`) from the stored study documents."""
    if section == LEC05:
        return _lec05(docs)
    if section == LEC01:
        return _lec01(docs)
    raise ValueError(f"unknown section {section!r}; expected {LEC05!r} or {LEC01!r}")


def write_section(readme, section: str, docs: dict) -> pathlib.Path:
    """Replace (or append) ``section`` at the end of ``readme``."""
    readme = pathlib.Path(readme)
    text = readme.read_text(encoding="utf-8")
    head = text.split(section, 1)[0].rstrip("\n")
    readme.write_text(head + "\n\n" + render(section, docs).strip() + "\n", encoding="utf-8")
    return readme
