// Loaded after RequireJS and before the widget embed manager (site/conf.py, nb_ipywidgets_js).
(function () {
    // RequireJS finds the widget modules the pages use in the copies next to this script
    // (_static/widgets/, put there by site/build.py), never on a CDN.
    var here = document.currentScript.src.replace(/[^/]*$/, "");
    window.require.config({
        paths: {"jupyter-matplotlib": here + "jupyter-matplotlib/index"},
    });
    // The embed manager typesets widget labels with MathJax 2's call, MathJax.Hub.Queue; the site
    // loads MathJax 3 (deferred, so it is there by DOMContentLoaded; the widgets render on load).
    // Forward the call to MathJax 3.
    document.addEventListener("DOMContentLoaded", function () {
        var mathjax = window.MathJax;
        if (!mathjax || mathjax.Hub || !mathjax.startup) return;
        mathjax.Hub = {
            Queue: function (job) {
                var element = job && job[2];
                mathjax.startup.promise = mathjax.startup.promise.then(function () {
                    return mathjax.typesetPromise(element ? [element] : undefined);
                });
            },
        };
    });
})();
