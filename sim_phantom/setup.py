from pathlib import Path

from setuptools import find_packages, setup

package_name = 'sim_phantom'


def model_files() -> list[tuple[str, list[str]]]:
    """Install the MJCF models and scenario YAML files under share/sim_phantom/."""
    out = []
    for sub in ('models', 'scenarios'):
        root = Path(package_name) / sub
        for d in sorted({p.parent for p in root.rglob('*') if p.is_file()}):
            files = sorted(str(p) for p in d.iterdir() if p.is_file())
            out.append((f'share/{package_name}/{d.relative_to(package_name)}', files))
    return out


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['models/*', 'models/*/*', 'scenarios/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        *model_files(),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='MuJoCo FR5 + probe + phantoms, the B-mode synthesizer and the phantom_sim node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'phantom_sim = sim_phantom.node:main',
        ],
        # The simulated probe as a frame source of the Sonologger driver.
        'sonologger_driver.frame_sources': [
            'sim = sim_phantom.ultrasound.frame_source:SimSource',
        ],
    },
)
