// @ts-check
// What the rider still has to do, from the estimator's structured reasons (`reason_details`:
// {code, message, have, need, unit}, same order as `reasons`): each as its sentence, with a
// progress bar when both have and need are numbers. Unknown codes are shown by their message; an
// estimate without `reason_details` (an older build) shows the `reasons` strings.

/**
 * @param {HTMLElement} list the <ul>
 * @param {{reasons?: string[], reason_details?: {code: string, message: string, have: number|null, need: number|null, unit: string|null}[]}} estimate
 */
export function renderReasons(list, estimate) {
  const details = Array.isArray(estimate.reason_details) ? estimate.reason_details : null;
  const items = details
    ? details.map((d, i) => reasonItem(d.message ?? estimate.reasons?.[i] ?? d.code, d))
    : (estimate.reasons ?? []).map((r) => reasonItem(r, null));
  list.replaceChildren(...items);
}

/**
 * @param {string} message
 * @param {{code: string, have: number|null, need: number|null, unit: string|null} | null} d
 */
function reasonItem(message, d) {
  const li = document.createElement("li");
  const text = document.createElement("span");
  text.textContent = message;
  li.append(text);
  if (!d) return li;
  li.dataset.code = d.code;
  if (typeof d.have === "number" && typeof d.need === "number" && d.need > 0) {
    const bar = document.createElement("progress");
    // Bounds shrink towards their target: progress is need / have; counts grow: have / need.
    const shrinking = d.code === "orientation_bound" || d.code === "bias_bound";
    bar.max = 1;
    bar.value = Math.max(
      0,
      Math.min(1, shrinking ? d.need / Math.max(d.have, 1e-12) : d.have / d.need),
    );
    const unit = d.unit ? ` ${d.unit}` : "";
    const label = `${fmt(d.have)} of ${fmt(d.need)}${unit}`;
    bar.setAttribute("aria-label", `${message}: ${label}`);
    bar.textContent = label;
    const small = document.createElement("small");
    small.textContent = shrinking
      ? ` now ${fmt(d.have)}${unit}, needed ${fmt(d.need)}${unit}`
      : ` ${label}`;
    li.append(bar, small);
  }
  return li;
}

/** @param {number} v */
function fmt(v) {
  return Math.abs(v) >= 100 || Number.isInteger(v) ? String(Math.round(v)) : v.toPrecision(2);
}

/**
 * The 95 % bound of the mounting, when the estimator gives one.
 * @param {HTMLElement} el
 * @param {{orientation_bound_95_deg?: number|null, acc_bias_bound_95_mps2?: number[]|null}} e
 */
export function renderBound(el, e) {
  const bound = e.orientation_bound_95_deg;
  el.hidden = typeof bound !== "number";
  if (typeof bound !== "number") return;
  const bias = Array.isArray(e.acc_bias_bound_95_mps2)
    ? Math.max(...e.acc_bias_bound_95_mps2) / 9.80665
    : null;
  el.textContent = `Mounting within ${bound.toFixed(1)}° (95 %)${bias == null ? "" : `, accelerometer bias within ${(bias * 1000).toFixed(0)} mg`}.`;
}
