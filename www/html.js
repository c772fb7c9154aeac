// Text made safe inside HTML or XML markup: the one escape of the runs table, its evaluation
// notes and the chart's SVG.
export const escape = (text) => String(text).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
