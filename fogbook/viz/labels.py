"""The one label table of fogbook's figures and sliders: English → Chinese, by edition.

Every figure fogbook builds is drawn in the edition's language (:func:`fogbook.language.language`:
``$FOGBOOK_LANG``, else the ``.fogbook-edition`` marker in the kernel's folder, else English). The viz
modules write their labels in English; :func:`localize` turns each text of a figure into Chinese just
before it is drawn (``viz.style.new_figure`` makes a ``viz.style.EditionFigure``, whose ``draw`` calls it, and
:class:`viz.explorer.Explorer` calls it before each frame), and :func:`translate` turns a slider label
or an explorer's description.

How a text is translated (:func:`translate`), in order:

1. a text listed in :data:`LABELS` whole is replaced by its Chinese;
2. a bilingual text "English · 中文" keeps its Chinese part (the English edition keeps both);
3. otherwise the leading phrase (up to the first ``(``, ``[``, ``:``, ``,``, ``=``, ``$`` or ``{``)
   is looked up, and the rest (units, symbols, values, formulas) is kept as written: "heading error
   (arcsec)" → "航向误差 (arcsec)";
4. a text with no listed phrase (numbers, symbols, names) is left as it is.

Units stay as Chinese technical texts write them (°/h, °/√h, s, arcsec). The Chinese terms follow
``data/glossary.csv`` (tests/test_viz_labels.py checks that every listed phrase occurs in a viz module,
and that glossary terms are rendered with the glossary's Chinese).
"""
from __future__ import annotations

import re

from matplotlib.figure import Figure
from matplotlib.text import Text

from ..language import check_language, language

__all__ = ["LABELS", "translate", "localize"]

#: English phrase (a whole label, or its leading phrase) → Chinese
LABELS: dict[str, str] = {
    "1-s level error": "1 s 水平误差",
    "ARW": "角随机游走",
    "ARW N": "角随机游走 N",
    "Allan deviation": "Allan 标准差",
    "H2 norm of the closed loop": "闭环 H2 范数",
    "Kerr bias": "克尔效应零偏",
    "LOS jitter 1σ": "视轴抖动 1σ",
    "MIOC–pigtail axis misalignment ξ": "Y 波导–尾纤轴对准误差 ξ",
    "Monte Carlo σ": "蒙特卡洛 σ",
    "Noise report": "噪声分析报告",
    "RMS heading error over": "航向误差均方根，海况数",
    "RMS of": "均方根，次数",
    "Sagnac scale factor K_s": "萨格奈克标度因数 K_s",
    "Schuler only": "仅舒勒振荡",
    "T sampling": "采样时间 T",
    "alignment time": "对准时间",
    "alignment time T": "对准时间 T",
    "angle": "角度",
    "angle error": "角度误差",
    "angle random walk": "角随机游走",
    "angle walks": "角度随机游走",
    "as ARW": "折算为角随机游走",
    "attitude": "姿态",
    "attitude error": "姿态误差",
    "averaging time": "平均时间",
    "bias": "零偏",
    "bias-modulation frequency f_m": "偏置调制频率 f_m",
    "body": "载体",
    "book": "书中",
    "broadband": "宽带光源",
    "budget σ": "误差预算 σ",
    "chamber": "温箱",
    "channel": "通道",
    "chi-square": "卡方",
    "closed form": "解析解",
    "cluster time tau": "簇时间 τ",
    "cluster time τ": "簇时间 τ",
    "coarse window": "粗对准窗口",
    "coherence length in the fibre": "光纤中的相干长度",
    "coil": "光纤环",
    "compensated − input": "补偿后 − 输入",
    "coning frequency Ψ": "圆锥运动频率 Ψ",
    "covariance": "协方差",
    "crossover": "交叉点",
    "data": "数据",
    "detected within": "检出时限",
    "detection rate": "检出率",
    "detector white + 1/f excess": "探测器白噪声 + 1/f 噪声",
    "detector white floor": "探测器白噪声底",
    "dwell": "驻留",
    "dwell per position T": "每位置驻留时间 T",
    "east": "东向",
    "ensemble": "集合平均",
    "error": "误差",
    "extinction": "消光比",
    "false alarms per fix": "每次定位的虚警数",
    "fault size": "故障大小",
    "fibre length L": "光纤长度 L",
    "final error": "最终误差",
    "fitted model": "拟合模型",
    "fitted tau range": "拟合的 τ 范围",
    "frequency": "频率",
    "full form": "完整形式",
    "full record": "完整记录",
    "grey residual statistic": "灰色残差统计量",
    "gyro noise alone": "仅陀螺噪声",
    "gyro output error": "陀螺输出误差",
    "gyros": "陀螺",
    "heading": "航向",
    "heading error": "航向误差",
    "heading error φ_U": "航向误差 φ_U",
    "heading ψ": "航向 ψ",
    "height": "高度",
    "held-out data": "留出数据",
    "horizontal": "水平",
    "horizontal error": "水平误差",
    "horizontal position": "水平位置",
    "index k": "序号 k",
    "input rate → output rate": "输入角速率 → 输出角速率",
    "integrated angle error": "积分角度误差",
    "laser": "激光光源",
    "latitude": "纬度",
    "level": "水平",
    "level error": "水平误差",
    "limit ± 1σ": "极限 ± 1σ",
    "mean NEES": "平均 NEES",
    "model ±1σ": "模型 ±1σ",
    "noise limits": "噪声极限",
    "north": "北向",
    "north-finding error budget by term": "寻北误差预算（按误差项）",
    "one record": "单条记录",
    "output / input": "输出 / 输入",
    "output − input": "输出 − 输入",
    "phase": "相位",
    "plain mean": "简单平均",
    "planted outlier": "人为植入的野值",
    "polarisation bias bound": "偏振误差零偏上界",
    "position change": "位置变化",
    "position drift": "位置漂移",
    "position error": "位置误差",
    "predicted limit": "预测极限",
    "proper frequency": "本征频率",
    "range of": "范围，记录数",
    "rate error": "角速率误差",
    "rate loop": "速率回路",
    "record": "记录",
    "record fraction": "记录比例",
    "rejected": "剔除",
    "rms rate error": "角速率误差均方根",
    "run": "运行（种子）",
    "running mean − Earth rate in body": "滑动平均 − 载体系地球自转角速度",
    "running mean − gravity reaction in body": "滑动平均 − 载体系重力反作用",
    "sample time": "采样时间",
    "sampling interval": "采样间隔",
    "short-time form": "短时形式",
    "shot only": "仅散粒噪声",
    "simulated": "仿真",
    "simulated N": "仿真 N",
    "simulated thermal error": "仿真温度误差",
    "simulated ± book error": "仿真 ± 书中误差",
    "square-wave duty cycle": "方波占空比",
    "static INS": "静止惯导",
    "statistic": "统计量",
    "step": "阶跃",
    "step response": "阶跃响应",
    "sway amplitude": "摇摆幅值",
    "temperature": "温度",
    "thermal test": "温度试验",
    "this source": "本光源",
    "threshold": "阈值",
    "time": "时间",
    "time since hand-over": "交接后时间",
    "time-domain simulation": "时域仿真",
    "total": "合计",
    "track-loop bandwidth": "跟踪回路带宽",
    "true bias": "真实零偏",
    "truth": "真值",
    "velocity": "速度",
    "velocity error": "速度误差",
    "weighted adaptive fusion": "加权自适应融合",
    "yaw error": "航向误差",
    "drift": "漂移",
    "Ψ coning": "Ψ 圆锥",
    "α half-cone": "α 半锥角",
    "φ-model": "φ 角误差模型",
    "φ_U error": "φ_U 误差",
}

_BILINGUAL = re.compile(r"^(?P<en>[^·]*?)\s*·\s*(?P<zh>[^·]*[\u3400-\u9fff][^·]*)$")
_HEAD = re.compile(r"^(?P<lead>\s*)(?P<head>[^(\[:,=${}]+?)(?P<tail>\s*[(\[:,=${].*)?$", re.S)


def translate(text: str, lang: str | None = None) -> str:
    """``text`` in the edition's language; see the module docstring for the rule.

    English text is returned unchanged.

    Parameters
    ----------
    text : str
        A figure text.
    lang : str, optional
        "en" or "zh"; default :func:`fogbook.language.language`.

    Returns
    -------
    str
        The text to draw.

    Raises
    ------
    TypeError
        If ``text`` is not a string.
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a string, got {type(text).__name__}")
    lang = language() if lang is None else check_language(lang)
    if lang == "en" or not text.strip():
        return text
    if text in LABELS:
        return LABELS[text]
    bilingual = _BILINGUAL.match(text)
    if bilingual:
        return bilingual.group("zh").strip()
    m = _HEAD.match(text)
    if m and m.group("head").strip() in LABELS:
        return m.group("lead") + LABELS[m.group("head").strip()] + (m.group("tail") or "")
    return text


def localize(fig: Figure, lang: str | None = None) -> Figure:
    """Turn every text of ``fig`` (titles, axis labels, legend entries, annotations) into the edition's language.

    In place; in the English edition nothing is touched.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    lang : str, optional
        "en" or "zh"; default :func:`fogbook.language.language`.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    lang = language() if lang is None else check_language(lang)
    if lang == "en":
        return fig
    for artist in fig.findobj(Text):
        text = artist.get_text()
        new = translate(text, lang)
        if new != text:
            artist.set_text(new)
    return fig
