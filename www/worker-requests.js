// @ts-check
// Request and reply over a Web Worker's messages, for the dashboard (main.js) and the live page:
// `send` posts `{id, type, ...payload}` and returns a promise that the reply carrying the same `id`
// settles — rejected with an Error when the reply is `{type: "error", message}` or the worker fails.

/** @typedef {{ id?: number, type: string, message?: string, [key: string]: any }} Reply */

export class WorkerRequests {
  constructor() {
    this.nextId = 1;
    /** @type {Map<number, { resolve: (reply: Reply) => void, reject: (error: Error) => void }>} */
    this.pending = new Map();
  }

  /**
   * Posts a request to `worker`; resolves with its reply.
   * @param {Worker} worker
   * @param {string} type
   * @param {Record<string, unknown>} [payload]
   * @param {Transferable[]} [transfer]
   * @returns {Promise<Reply>}
   */
  send(worker, type, payload = {}, transfer = []) {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      worker.postMessage({ id, type, ...payload }, transfer);
    });
  }

  /**
   * Settles the request that `reply` answers: rejects on an error reply, else resolves.
   * @param {Reply} reply
   * @returns {boolean} false when the reply answers no pending request
   */
  settle(reply) {
    const p = reply.id === undefined ? undefined : this.pending.get(reply.id);
    if (!p || reply.id === undefined) return false;
    this.pending.delete(reply.id);
    if (reply.type === "error") p.reject(new Error(reply.message ?? "the worker failed"));
    else p.resolve(reply);
    return true;
  }

  /**
   * Rejects every pending request (the worker stopped or was replaced).
   * @param {Error} error
   */
  failAll(error) {
    for (const { reject } of this.pending.values()) reject(error);
    this.pending.clear();
  }
}
