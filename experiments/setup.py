from pathlib import Path

from setuptools import find_packages, setup

package_name = 'experiments'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['scenarios/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/scenarios',
         sorted(str(p) for p in Path(package_name, 'scenarios').glob('*.yaml'))),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description=('Experiment drivers that run the live stack and write results/: the force-bench '
                 'experiments and their console.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'force_experiments = experiments.force_bench:main',
            'force_console = experiments.console:main',
            'monitor_console = experiments.monitor_console:main',
        ],
    },
)
