from setuptools import find_packages, setup

package_name = 'dataset_tools'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='Sonologger session analysis: latency, segmentation, labels, statistics, DIMC '
                'parameters, IMU validation, scoring and figures.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'rus_dataset = dataset_tools.cli:main',
            'imu_validation = dataset_tools.imu_validation:main',
        ],
    },
)
