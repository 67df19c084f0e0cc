// @ts-check
// The Screen Wake Lock API for the live page: the screen stays on while something is recording
// (a Bluetooth link, the phone's sensors or a replay), and is let go when nothing is. The browser
// drops the lock when the page is hidden; it is asked for again when the page is shown.

export class ScreenAwake {
  constructor(onChange = () => {}) {
    /** @type {any} */
    this.sentinel = null;
    this.wanted = false;
    this.onChange = onChange;
    document.addEventListener("visibilitychange", () => {
      if (document.visibilityState === "visible" && this.wanted && !this.sentinel) this.request();
    });
  }

  /** Whether the browser has the API. */
  static supported() {
    return (
      "wakeLock" in navigator &&
      typeof (/** @type {any} */ (navigator).wakeLock?.request) === "function"
    );
  }

  /** Keeps the screen on (or says why it cannot). */
  async request() {
    this.wanted = true;
    if (!ScreenAwake.supported() || this.sentinel) return;
    try {
      this.sentinel = await /** @type {any} */ (navigator).wakeLock.request("screen");
      this.sentinel.addEventListener?.("release", () => {
        this.sentinel = null;
        this.onChange(false);
      });
      this.onChange(true);
    } catch (e) {
      this.onChange(false, `The screen may sleep: the wake lock was refused (${e?.message ?? e}).`);
    }
  }

  /** Lets the screen sleep again. */
  async release() {
    this.wanted = false;
    const s = this.sentinel;
    this.sentinel = null;
    if (s) await s.release();
    this.onChange(false);
  }
}
