"""nbval settings for the notebooks: chapters/ and solutions/ (strict mode: every stored text
output is compared).

stderr is left out of the comparison: warnings and progress bars carry temporary paths and
timings. Widget views carry random model ids. PNG images are skipped by nbval already.
"""


def pytest_collectstart(collector):
    if collector.fspath and collector.fspath.ext == ".ipynb":
        collector.skip_compare += ("stderr", "application/vnd.jupyter.widget-view+json")
