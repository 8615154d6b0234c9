from pathlib import Path

from setuptools import find_packages, setup

package_name = 'sim_datasets'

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
    description=('Offline simulated data: freehand demonstration corpora, the teleoperated IMU '
                 'recording, perception training and evaluation sets.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'demo_generator = sim_datasets.demos.cli:main',
            'teleop_imu_recording = sim_datasets.teleop_recording:main',
            'imu_validation_sim = sim_datasets.teleop_recording:table2_main',
            'us_perception_train = sim_datasets.perception.train:main',
            'us_perception_eval = sim_datasets.perception.evaluate:main',
        ],
    },
)
